"""Tests of ``petriflow check`` (petriflow/cli/_check.py), through ``petriflow.cli.main``."""

from __future__ import annotations

import json
import re
import time
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from petriflow.cli import main
from petriflow.nets import Net
from petriflow.nets.pnml import write_pnml

if TYPE_CHECKING:
    from tests.conftest import MccModel


def pnml(tmp_path: Path, net: Net) -> str:
    path = tmp_path / f"{net.name}.pnml"
    write_pnml(net, path)
    return str(path)


@pytest.fixture
def cycle(tmp_path: Path) -> str:
    return pnml(tmp_path, Net.from_arcs(pre={"go": ["a"], "back": ["b"]},
                                        post={"go": ["b"], "back": ["a"]},
                                        initial={"a": 1}, name="cycle"))


@pytest.fixture
def stuck(tmp_path: Path) -> str:
    # a then b: dead after two steps; c can never fire.
    return pnml(tmp_path, Net.from_arcs(pre={"a": ["p"], "b": ["q"], "c": ["r"]},
                                        post={"a": ["q"], "b": ["s"]},
                                        initial={"p": 1}, name="stuck"))


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, list[str], str]:
    code = main(["check", *argv])
    out, err = capsys.readouterr()
    return code, out.splitlines(), err


def ran_methods(ran: str) -> list[tuple[str, str]]:
    """``(method, outcome)`` of each part of a ``; ran ...`` suffix."""
    parts = ran.removesuffix(")").split(", ")
    found = [re.fullmatch(r"(.+) (\d+\.\d\d) s (.+)", part) for part in parts]
    return [(m.group(1), m.group(3)) for m in found if m is not None]


def test_a_cycle_holds(cycle: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, lines, err = run(capsys, cycle)
    assert code == 0 and err == ""
    # The depth-first probe sees a space this small whole, before any proof is tried.
    assert lines == ["cycle: deadlock   holds  (reduced depth-first search, 2 states)",
                     "cycle: safe       holds  (depth-first search, 2 states)"]
    code, lines, err = run(capsys, cycle, "--property", "live")
    assert code == 0 and lines == ["cycle: live       holds  (structural: siphon-trap)"]


def test_without_structural_proofs_the_searches_decide(
    cycle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, lines, _ = run(capsys, cycle, "--no-structural", "--property",
                         "deadlock,safe,live,no-dead-transitions,reversible")
    assert code == 0
    assert lines == ["cycle: deadlock   holds  (reduced depth-first search, 2 states)",
                     "cycle: safe       holds  (depth-first search, 2 states)",
                     "cycle: live       holds  (full search, 2 states)",
                     "cycle: no-dead-transitions holds  (full search, 2 states)",
                     "cycle: reversible holds  (full search, 2 states)"]
    code, lines, _ = run(capsys, cycle, "--no-structural", "--no-por", "--property", "deadlock")
    assert lines == ["cycle: deadlock   holds  (depth-first search, 2 states)"]


def test_a_deadlock_is_shown_with_its_trace(stuck: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, lines, _ = run(capsys, stuck, "--property", "deadlock,no-dead-transitions")
    assert code == 1
    head, ran = lines[0].split("; ran ")
    assert head == "stuck: deadlock   violated after 2 steps  (full search, 3 states"
    # The portfolio's methods in turn: the depth-first probe finds the deadlock, the full
    # search shortens its trace.
    assert ran_methods(ran) == [("reduced depth-first search", "violated"),
                                ("full search", "shortened")]
    assert lines[1:] == [

        "    1. a fired",
        "    2. b fired",
        "  dead marking:",
        "    place s holds 1 token",
        "stuck: no-dead-transitions violated: dead transitions c  (full search, 3 states)",
    ]


def test_live_means_every_transition_can_always_fire_again(
    stuck: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, lines, _ = run(capsys, stuck, "--property", "live")
    assert code == 1
    assert lines == [
        "stuck: live       violated after 2 steps: then a, b, c can never fire again  "
        "(full search, 3 states)",
        "    1. a fired",
        "    2. b fired",
        "  final marking:",
        "    place s holds 1 token",
    ]
    # no transition is dead, yet the net is not live: 'start' fires once only
    once = pnml(tmp_path, Net.from_arcs(pre={"start": ["s"], "go": ["a"], "back": ["b"]},
                                        post={"start": ["a"], "go": ["b"], "back": ["a"]},
                                        initial={"s": 1}, name="once"))
    code, lines, _ = run(capsys, once, "--no-structural", "--property",
                         "deadlock,no-dead-transitions,live")
    assert code == 1 and lines[:3] == [
        "once: deadlock   holds  (reduced depth-first search, 3 states)",
        "once: no-dead-transitions holds  (full search, 3 states)",
        "once: live       violated after 1 step: then start can never fire again  "
        "(full search, 3 states)"]


def test_json_gives_one_object_per_property(stuck: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, lines, _ = run(capsys, stuck, "--json", "--property",
                         "deadlock,safe,no-dead-transitions,live")
    assert code == 1
    records = [json.loads(line) for line in lines]
    assert [(r["net"], r["property"], r["verdict"]) for r in records] == [
        ("stuck", "deadlock", "violated"), ("stuck", "safe", "holds"),
        ("stuck", "no-dead-transitions", "violated"), ("stuck", "live", "violated")]
    deadlock, safe, dead, live = records
    assert deadlock["trace"] == ["a", "b"] and deadlock["method"] == "explicit"
    assert deadlock["final"] == ["place s holds 1 token"]
    assert deadlock["stats"]["states"] == 3
    assert deadlock["stats"]["stopped"] is True
    assert deadlock["stats"]["edges_counted"] == "edges explored before the search stopped"
    assert safe["method"] == "dfs"  # the depth-first probe sees the 3 markings
    assert dead["details"]["dead"] == ["c"] and dead["trace"] is None
    assert live["trace"] == ["a", "b"] and live["details"]["not_live"] == ["a", "b", "c"]


def test_a_budget_gives_inconclusive(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    counter = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p", "q"]}, initial={"p": 1},
                            name="counter")
    path = pnml(tmp_path, counter)
    code, lines, _ = run(capsys, path, "--property", "deadlock", "--max-states", "50")
    assert code == 0  # p is a marked trap and the only siphon: t is never disabled
    code, lines, _ = run(capsys, path, "--property", "deadlock", "--max-states", "50",
                         "--no-structural")
    assert code == 3 and "unbounded" in lines[0]
    n = 10
    pre = {f"go{i}": [f"a{i}"] for i in range(n)} | {f"back{i}": [f"b{i}"] for i in range(n)}
    post = {f"go{i}": [f"b{i}"] for i in range(n)} | {f"back{i}": [f"a{i}"] for i in range(n)}
    toggles = Net.from_arcs(pre=pre, post=post, initial={f"a{i}": 1 for i in range(n)},
                            name="toggles")
    argv = [pnml(tmp_path, toggles), "--property", "deadlock", "--max-states", "50",
            "--no-structural"]
    code, lines, _ = run(capsys, *argv)
    assert code == 0
    assert lines == ["toggles: deadlock   holds  (reduced depth-first search, 12 states)"]
    code, lines, _ = run(capsys, *argv, "--no-por")
    assert code == 3
    assert lines[0].startswith("toggles: deadlock   inconclusive: ")
    assert "max_states=50 reached" in lines[0]


def test_violated_wins_over_inconclusive(tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p", "q"]}, initial={"p": 1, "q": 1},
                        name="grows")
    code, lines, _ = run(capsys, pnml(tmp_path, net), "--max-states", "50", "--no-structural")
    assert code == 1
    assert "inconclusive" in lines[0] and "safe       violated after 1 step:" in lines[1]


def test_render_trace_draws_the_dead_marking(
    stuck: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "dead.dot"
    code, _, err = run(capsys, stuck, "--property", "deadlock", "--render-trace", str(out))
    assert code == 1 and "dead.dot" in err
    assert "s" in out.read_text()


def test_render_trace_without_a_violation_says_so(
    cycle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "none.svg"
    code, _, err = run(capsys, cycle, "--render-trace", str(out))
    assert code == 0 and "no violation" in err and not out.exists()


@pytest.mark.parametrize("argv, message", [
    (["--property", "deadlock,fast"], "unknown property fast; choose from: deadlock"),
    (["--max-states", "0"], "argument --max-states: '0' is not a number of states"),
    (["--max-states", "many"], "argument --max-states: 'many' is not a number of states"),
    (["--timeout", "-1"], "argument --timeout: '-1' is not a number of seconds"),
    (["--timeout", "0"], "argument --timeout: '0' is not a number of seconds"),
    (["--timeout", "inf"], "argument --timeout: 'inf' is not a number of seconds; give a "
                           "finite number > 0"),
    (["--timeout", "nan"], "argument --timeout: 'nan' is not a number of seconds"),
    (["--timeout", "1e400"], "argument --timeout: '1e400' is not a number of seconds"),
])
def test_bad_input_exits_2(cycle: str, argv: list[str], message: str,
                           capsys: pytest.CaptureFixture[str]) -> None:
    code, lines, err = run(capsys, cycle, *argv)
    assert code == 2 and lines == []
    assert message in err and err.count("\n") == 1


def test_a_missing_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, str(tmp_path / "nothing.pnml"))
    assert code == 2 and "no such file" in err


def test_mcc_models_agree_with_the_known_answers(
    mcc_models: dict[str, MccModel], capsys: pytest.CaptureFixture[str]
) -> None:
    for name in ("ERK-PT-000001", "Angiogenesis-PT-01", "ShieldRVt-PT-001A", "Sudoku-PT-AN01",
                 "Raft-PT-02"):
        model = mcc_models[name]
        code, lines, _ = run(capsys, str(model.path), "--json", "--property", "deadlock,safe")
        deadlock, safe = (json.loads(line) for line in lines)
        assert deadlock["verdict"] == ("violated" if model.deadlock else "holds"), name
        assert safe["verdict"] == ("holds" if model.max_tokens_in_place == 1 else "violated")
        assert code == (1 if model.deadlock else 0)
    erk = mcc_models["ERK-PT-000001"]
    _, lines, _ = run(capsys, str(erk.path))
    assert lines[0] == "ERK-PT-000001: deadlock   holds  (reduced depth-first search, 12 states)"


def test_dead_transitions_with_and_without_reduction_agree(
    mcc_models: dict[str, MccModel], capsys: pytest.CaptureFixture[str]
) -> None:
    path = str(mcc_models["Angiogenesis-PT-01"].path)
    # without the symbolic search (and the explicit probe before it) the stubborn sets decide
    _, reduced, _ = run(capsys, path, "--json", "--property", "no-dead-transitions",
                        "--no-symbolic")
    _, full, _ = run(capsys, path, "--json", "--property", "no-dead-transitions", "--no-por",
                     "--no-symbolic")
    a, b = json.loads(reduced[0]), json.loads(full[0])
    assert a["method"] == "explicit+por" and b["method"] == "explicit"
    assert a["verdict"] == b["verdict"] == "violated"
    assert sorted(a["details"]["dead"]) == sorted(b["details"]["dead"])


def test_kanban_is_proved_deadlock_free_after_the_probes(
    mcc_models: dict[str, MccModel], capsys: pytest.CaptureFixture[str]
) -> None:
    model = mcc_models["Kanban-PT-02000"]
    code, lines, _ = run(capsys, str(model.path), "--property", "deadlock")
    head, ran = lines[0].split("; ran ")
    assert code == 0 and head == "Kanban-PT-02000: deadlock   holds  (structural: siphon-trap"
    # Only the probes' few thousand markings, then the proof.
    assert ran_methods(ran) == [("reduced depth-first search", "stopped"),
                                ("full search", "stopped"), ("siphon-trap", "holds")]


def test_a_reduced_trace_says_when_it_may_not_be_shortest(
    mcc_models: dict[str, MccModel], capsys: pytest.CaptureFixture[str]
) -> None:
    # The reduced depth-first search finds a deadlock in 17 states (the reduced
    # breadth-first one in 65536); the full one runs out before it confirms the shortest.
    path = str(mcc_models["Referendum-PT-0015"].path)
    code, lines, _ = run(capsys, path, "--property", "deadlock", "--max-states", "70000")
    assert code == 1
    assert ("violated after 16 steps  (reduced depth-first search, 17 states; "
            "a shorter trace may exist; ran ") in lines[0]
    assert ran_methods(lines[0].split("; ran ")[1])[-1] == ("full search", "stopped")
    code, lines, _ = run(capsys, path, "--property", "deadlock", "--max-states", "70000",
                         "--json")
    record = json.loads(lines[0])
    assert record["shortest"] is False and record["method"] == "dfs+por"
    assert [m["outcome"] for m in record["methods"]][-2:] == ["violated", "stopped"]


CHAIN = '''
from petriflow import Graph, node


@node
def src() -> int:
    return 0


@node
def stage(x: int) -> int:
    return x


@node
def sink(x: int) -> None:
    pass


graph = Graph("chain")
prev = graph.add(src, "n0").out
for i in range(1, 59):
    s = graph.add(stage, f"n{i}")
    graph.connect(prev, s.x)
    prev = s.out
graph.connect(prev, graph.add(sink, "n59").x)
'''


def test_a_60_node_chain_is_answered_by_a_search_not_a_slow_proof(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Its siphon-trap and invariant queries took z3 15 s each; 475 markings settle both.
    path = tmp_path / "chain.py"
    path.write_text(CHAIN)
    # reduced by default (it is large): fewer states of the reduced nets, which the
    # output says it counted; unreduced, the same answers from its 475 markings
    code, lines, _ = run(capsys, str(path), "--json")
    assert code == 0
    for line in lines:
        record = json.loads(line)
        assert record["verdict"] == "holds"
        assert not any(m["method"].startswith("structural:") for m in record["methods"])
        if record["reduction"] is None:
            # the depth-first probe runs before the reduction and settled the whole
            # stubborn-set space first: on a quick machine its 475 markings fit its 2 ms
            assert record["methods"][0]["method"].startswith("dfs")
            assert record["stats"]["states"] <= 475
        else:
            assert record["stats"]["states"] < 475
    code, lines, _ = run(capsys, str(path), "--json", "--no-reduce")
    assert code == 0
    deadlock, safe = (json.loads(line) for line in lines)
    assert deadlock["verdict"] == safe["verdict"] == "holds"
    assert deadlock["method"] in ("dfs+por", "explicit") and deadlock["stats"]["states"] == 475
    assert safe["method"] in ("dfs", "explicit") and safe["stats"]["states"] == 475
    assert not any(m["method"].startswith("structural:") for m in deadlock["methods"])


def test_a_small_timeout_still_finds_the_philosophers_deadlock(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
    from philosophers import philosophers

    path = pnml(tmp_path, philosophers(12))
    code, lines, _ = run(capsys, path, "--property", "deadlock", "--timeout", "5", "--json")
    assert code == 1
    record = json.loads(lines[0])
    assert record["verdict"] == "violated" and len(record["trace"]) >= 12
    assert record["shortest"] in (True, False)
    assert [m["outcome"] for m in record["methods"]].count("violated") >= 1


@pytest.mark.parametrize("prop", ["deadlock", "no-dead-transitions"])
def test_an_unbounded_net_is_answered_without_a_budget(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], prop: str) -> None:
    # the stubborn-set searches have no covering test: they ran for ever on these nets
    grow = pnml(tmp_path, Net.from_arcs(pre={"t": ["p"]}, post={"t": {"p": 2}},
                                        initial={"p": 1}, name="grow"))
    code, lines, _ = run(capsys, grow, "--property", prop, "--no-structural")
    if prop == "deadlock":
        assert code == 3 and "unbounded" in lines[0]
    else:
        assert code == 0 and lines[0].startswith("grow: no-dead-transitions holds")


def test_timeout_bounds_the_whole_command_and_shares_it_between_the_checks(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # person following: loading, compiling, reducing and both checks, in one budget
    example = Path(__file__).resolve().parents[2] / "examples" / "person_following.py"
    started = time.monotonic()
    code, lines, _ = run(capsys, str(example), "--timeout", "4", "--json")
    took = time.monotonic() - started
    assert code in (0, 3)
    assert took < 4 + 2.5, took  # a search stops after the chunk in which time ran out
    records = [json.loads(line) for line in lines]
    assert [r["property"] for r in records] == ["deadlock", "safe"]
    for r in records:  # reduced (568 places and transitions), or skipped once time ran out
        assert r["reduction"] is not None or "ran out before this check" in r["reason"]


def test_timeout_is_shared_with_the_fsm_equivalence_check(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # the mission graph unreduced: the equivalence alone would run on for minutes; it gets
    # what the deadlock check left of the one budget, not a whole --timeout of its own
    example = Path(__file__).resolve().parents[2] / "examples" / "fetch_delivery_sdf.py"
    started = time.monotonic()
    code, lines, _ = run(capsys, str(example), "--timeout", "6", "--json", "--no-reduce",
                         "--property", "deadlock,fsm-equivalence")
    took = time.monotonic() - started
    assert code in (0, 1, 3)
    assert took < 6 + 4, took
    records = [json.loads(line) for line in lines if '"fsm-equivalence"' in line]
    assert records and all(r["verdict"] == "inconclusive" for r in records)
    # the equivalence ran on what was left: less than the whole budget less its reserve
    assert all(r["stats"]["seconds"] < 6 - 0.6 for r in records), records


def test_no_reduce_checks_the_net_as_it_is(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "chain.py"
    path.write_text(CHAIN)
    code, lines, _ = run(capsys, str(path), "--json", "--no-reduce", "--property", "deadlock")
    record = json.loads(lines[0])
    assert code == 0 and record["reduction"] is None
    assert not any(m["method"] == "reduce" for m in record["methods"])
