"""Tests of ``petriflow equiv`` and ``check --property fsm-equivalence``, through ``main``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from petriflow.cli import main

FIXTURES = Path(__file__).parents[1] / "check" / "fixtures"
BLINKER = str(FIXTURES / "blinker_fsm.py")
MAP = str(FIXTURES / "blinker_fsm_map.toml")


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_equiv_proves_the_sdf_graph_and_the_afg_trace_equivalent(
        capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "equiv", f"{BLINKER}:blinker", f"{BLINKER}:blinker_afg",
                       "--map", MAP)
    assert code == 0
    assert out.startswith("blinker ~ blinker_afg: trace equivalence holds")
    assert run(capsys, "equiv", f"{BLINKER}:blinker", f"{BLINKER}:blinker_afg", "--map", MAP,
               "--no-por")[0] == 0


def test_equiv_refutes_branching_bisimulation_with_both_runs(
        capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "equiv", f"{BLINKER}:blinker", f"{BLINKER}:blinker_afg",
                       "--map", MAP, "--equivalence", "branching")
    assert code == 1
    assert "violated after switch_on·switch_off" in out
    assert "model A:" in out and "model B:" in out
    assert "FSM ctl went from on to off" in out  # model A's run in graph terms
    assert "event on.e_switch_off triggered" in out  # model B's


def test_equiv_json_gives_the_distinguishing_trace(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "equiv", f"{BLINKER}:blinker", f"{BLINKER}:blinker_afg",
                       "--map", MAP, "--equivalence", "weak", "--json")
    record = json.loads(out)
    assert code == 1 and record["verdict"] == "violated"
    assert record["details"]["trace"] == ["switch_on", "switch_off"]
    assert record["details"]["b_transitions"][-1] == "on.e_switch_off/fire[process][active]"


def test_equiv_budget_gives_inconclusive(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "equiv", f"{BLINKER}:blinker", f"{BLINKER}:blinker_afg",
                       "--map", MAP, "--max-states", "20")
    assert code == 3 and "inconclusive" in out


def test_equiv_json_mapping_and_bad_input(capsys: pytest.CaptureFixture[str],
                                          tmp_path: Path) -> None:
    mapping = tmp_path / "map.json"
    mapping.write_text(json.dumps({"labels": {"on": {"a": "fsm:ctl.switch_on",
                                                     "b": "activate:on"}},
                                   "equivalence": "trace"}))
    code, _, _ = run(capsys, "equiv", f"{BLINKER}:blinker", f"{BLINKER}:blinker_afg",
                     "--map", str(mapping))
    assert code == 0
    code, _, err = run(capsys, "equiv", BLINKER, f"{BLINKER}:blinker", "--map", str(mapping))
    assert code == 2 and "defines 2 graphs; say which" in err
    code, _, err = run(capsys, "equiv", f"{BLINKER}:nope", f"{BLINKER}:blinker",
                       "--map", str(mapping))
    assert code == 2 and "has no graph 'nope'" in err
    mapping.write_text(json.dumps({"labels": {"on": {"a": "activate:nobody",
                                                     "b": "activate:on"}}}))
    code, _, err = run(capsys, "equiv", f"{BLINKER}:blinker_afg", f"{BLINKER}:blinker_afg",
                       "--map", str(mapping))
    assert code == 2 and "active node 'nobody'" in err


def test_check_fsm_equivalence_on_a_graph_file(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "check", BLINKER, "--property", "fsm-equivalence")
    lines = out.splitlines()
    assert code == 1  # the SDF+ graph is only trace equivalent to its FSM
    assert lines[0].startswith("blinker: fsm-equivalence violated after 15 steps")
    assert "  the FSM:" in lines and "  the graph:" in lines
    assert lines[-1].startswith("blinker_afg: fsm-equivalence holds")


def test_check_fsm_equivalence_with_another_equivalence_and_no_reduction(
        capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "check", BLINKER, "--property", "fsm-equivalence",
                       "--equivalence", "trace", "--no-por")
    assert code == 0, out
    assert [line.split(":")[0] for line in out.splitlines()] == ["blinker", "blinker_afg"]


def test_check_proves_the_fetch_cube_machine(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "check", str(FIXTURES / "fetch_cube_fsm.py"), "--property",
                       "fsm-equivalence")
    assert code == 0 and out.startswith("fetch_cube_afg: fsm-equivalence holds  (reduced "
                                        "search, "), out


def test_check_fsm_equivalence_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "check", BLINKER, "--property", "fsm-equivalence", "--json")
    records = [json.loads(line) for line in out.splitlines()]
    assert code == 1
    assert [r["verdict"] for r in records] == ["violated", "holds"]
    assert records[0]["details"]["fsm_trace"][-1] == "takes switch_off: on -> off"


def test_check_fsm_equivalence_needs_a_named_fsm(capsys: pytest.CaptureFixture[str],
                                                tmp_path: Path) -> None:
    plain = tmp_path / "plain.py"
    plain.write_text("from petriflow.graph import Graph\ngraph = Graph('lonely')\n")
    code, _, err = run(capsys, "check", str(plain), "--property", "fsm-equivalence")
    assert code == 2 and "graph 'lonely' names no FSM" in err


@pytest.mark.parametrize("entry", ["(1, 2, 3)", "()", "'fsm'", "[1] * 1000"])
def test_a_bad_fsms_entry_is_refused_in_one_line(tmp_path: Path, entry: str,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "afg.py"
    path.write_text("from petriflow import Graph, node\n\n@node\ndef src() -> int:\n"
                    "    return 1\n\n@node\ndef sink(x: int) -> None:\n    pass\n\n"
                    "graph = Graph('g', level='afg')\n"
                    "graph.connect(graph.add(src, 's').out, graph.add(sink, 'd').x)\n"
                    f"fsms = {{'g': {entry}}}\n", encoding="utf-8")
    assert main(["check", str(path), "--property", "fsm-equivalence"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("petriflow check: error: fsms['g'] must be an FSM or (FSM, "
                          "FsmMapping); got ") and err.count("\n") == 1 and len(err) < 200
