"""Promela export and spin: the model's text, and spin's counts against an independent BFS."""

from __future__ import annotations

import csv
import re
import shutil
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.errors import ExportError
from petriflow.nets import Net, enabled
from petriflow.nets import promela as promela_module
from petriflow.nets.pnml import read_pnml
from petriflow.nets.promela import (
    SpinResult,
    promela_identifier,
    run_spin,
    to_promela,
    write_promela,
)
from tests.conftest import MCC_DIR as MCC
from tests.conftest import NO_SPIN
from tests.oracle import breadth_first, dead

KNOWN = {r["model"]: r for r in csv.DictReader((MCC / "known.csv").read_text().splitlines())}
SMALL_MCC = ["Sudoku-PT-AN01", "ERK-PT-000001", "ShieldRVt-PT-001A", "Angiogenesis-PT-01",
             "Raft-PT-02"]

needs_spin = pytest.mark.skipif(
    shutil.which("spin") is None or shutil.which("cc") is None,
    reason=NO_SPIN,
)


def reachable(net: Net) -> SpinResult:
    """Spin's counts by the tests' oracle: markings, firings, and whether one is dead."""
    space = breadth_first(net)
    assert space is not None  # no cap
    firings = sum(len(enabled(net, m)) for m in space)
    return SpinResult(len(space), firings, bool(dead(net, space)))


# -- names and text --------------------------------------------------------------------


@settings(max_examples=100, deadline=None)
@given(st.lists(st.text(st.sampled_from("a_2f/⊥") | st.characters(), max_size=6),
                min_size=2, max_size=2, unique=True))
def test_identifiers_are_valid_and_collision_free(pair: list[str]) -> None:
    first, second = (promela_identifier(name) for name in pair)
    assert first != second
    assert re.fullmatch(r"p[le]_[A-Za-z0-9_]*", first)


def test_identifiers_follow_the_documented_escape() -> None:
    assert promela_identifier("c/buf[⊥]") == "pe_c_2f_buf_5b__22a5__5d_"
    assert promela_identifier("k.e/fire[h]") == "pe_k_2e_e_2f_fire_5b_h_5d_"
    assert promela_identifier("a_b/") == "pe_a__b_2f_"
    assert promela_identifier("Rows_0_0") == "pl_Rows_0_0"
    assert promela_identifier("do") == "pl_do" and promela_identifier("") == "pl_"


def transition_line(text: str, name: str) -> str:
    return next(line for line in text.splitlines() if line.endswith(f"/* {name} */"))


def test_one_guarded_d_step_per_transition_and_read_arcs_only_guard() -> None:
    net = Net.from_arcs(pre={"t": {"p": 2}, "u": ["q"]}, read={"t": ["r"]},
                        post={"t": ["q"], "u": ["p"]}, initial={"p": 2, "r": 1})
    text = to_promela(net)
    assert text.count("d_step") == 2 and text.count("active proctype") == 1
    assert "byte pl_p = 2;" in text and "byte pl_r = 1;" in text
    line = transition_line(text, "t")
    assert "pl_p >= 2 && pl_r >= 1 ->" in line
    assert "pl_r =" not in line and "pl_p = pl_p - 2" in line and "pl_q = pl_q + 1" in line


def test_a_read_and_a_consuming_arc_on_one_place_need_the_larger_weight() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, read={"t": {"p": 3}}, initial={"p": 3})
    assert "pl_p >= 3 -> pl_p = pl_p - 1 }" in transition_line(to_promela(net), "t")


def test_transitions_without_inputs_or_effects() -> None:
    net = Net.from_arcs(read={"look": ["p"]}, transitions=["idle"], initial={"p": 1})
    text = to_promela(net)
    assert "d_step { pl_p >= 1 -> skip }" in transition_line(text, "look")
    assert "d_step { true -> skip }" in transition_line(text, "idle")


def test_a_net_without_transitions_still_has_a_loop_that_blocks() -> None:
    text = to_promela(Net.from_arcs(initial={"p": 1}))
    assert "    do\n    :: false  /* the net has no transitions */\n    od" in text


@pytest.mark.parametrize(
    ("tokens", "max_tokens", "kind"),
    [(1, None, "byte"), (255, None, "byte"), (256, None, "short"), (2000, None, "short"),
     (1, 40000, "int"), (2**31 - 1, None, "int")],
)
def test_the_type_is_the_smallest_that_holds_the_counts(
    tokens: int, max_tokens: int | None, kind: str
) -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, initial={"p": tokens})
    assert f"{kind} pl_p = {tokens};" in to_promela(net, max_tokens=max_tokens)


def test_counts_beyond_int_are_refused() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, initial={"p": 2**31})
    with pytest.raises(ExportError, match="widest type, int, holds at most 2147483647"):
        to_promela(net)


@pytest.mark.parametrize("max_tokens", [-1, 1.5])
def test_a_bad_max_tokens_is_refused(max_tokens: int) -> None:
    with pytest.raises(ExportError, match="is not a token count; give an int >= 0"):
        to_promela(Net.from_arcs(pre={"t": ["p"]}), max_tokens=max_tokens)


def test_a_bad_hash_size_is_refused() -> None:
    with pytest.raises(ExportError, match="hash_bits=4 is out of range"):
        run_spin(Net.from_arcs(pre={"t": ["p"]}), hash_bits=4)


def test_every_increment_asserts_it_fits_the_type() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": {"q": 3, "p": 1}}, initial={"p": 300})
    line = transition_line(to_promela(net), "t")
    assert "assert(pl_q <= 32764)" in line and "assert(pl_p" not in line


def test_names_reach_comments_only_as_closed_ascii() -> None:
    net = Net.from_arcs(pre={"end */ x ⊥": ["p"]}, name="n")
    text = to_promela(net)
    assert text.isascii() and "/* end *\\/ x \\u22a5 */" in text


def test_write_promela(tmp_path: Path) -> None:
    net = Net.from_arcs(pre={"t": ["p"]})
    write_promela(net, tmp_path / "n.pml")
    assert (tmp_path / "n.pml").read_text() == to_promela(net)


# -- spin ------------------------------------------------------------------------------

SMALL = {
    "deadlocking chain": Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["q"], "b": ["r"]},
                                       initial={"p": 1}),
    "live toggle": Net.from_arcs(pre={"switch_on": ["down"], "switch_off": ["up"]},
                                 post={"switch_on": ["up"], "switch_off": ["down"]},
                                 initial={"down": 1}),
    "weights and read arcs": Net.from_arcs(
        pre={"take": {"pool": 2}, "give": ["held"], "peek": ["held"]},
        read={"take": ["key"], "peek": ["key"]},
        post={"take": ["held"], "give": {"pool": 2}, "peek": ["held"]},
        initial={"pool": 5, "key": 1},
    ),
    "parallel and self-loop firings": Net.from_arcs(
        pre={"x": ["p"], "y": ["p"], "loop": ["q"]}, post={"x": ["q"], "y": ["q"], "loop": ["q"]},
        read={"stay": ["p"]}, initial={"p": 2},
    ),
    "no transitions": Net.from_arcs(initial={"p": 1}),
    "short counts": Net.from_arcs(pre={"drain": ["big"]}, post={"drain": ["small"]},
                                  initial={"big": 300}),
}


@needs_spin
@pytest.mark.parametrize("name", list(SMALL))
def test_spin_agrees_with_a_bfs_over_fire(name: str, tmp_path: Path) -> None:
    net = SMALL[name]
    assert run_spin(net, workdir=tmp_path, hash_bits=16) == reachable(net)
    assert (tmp_path / "net.pml").read_text() == to_promela(net)


@needs_spin
@pytest.mark.parametrize("model", SMALL_MCC)
def test_spin_matches_the_mcc_answers_and_the_bfs(model: str) -> None:
    net = read_pnml(MCC / f"{model}.pnml")
    known = KNOWN[model]
    expected = SpinResult(int(known["states"]), int(known["state_edges"]),
                          known["deadlock"] == "TRUE")
    assert reachable(net) == expected
    assert run_spin(net, hash_bits=18) == expected


@needs_spin
def test_the_search_depth_grows_past_pans_first_limit() -> None:
    # 120 000 firings in a row: deeper than the 100 000 steps pan is first given.
    net = Net.from_arcs(pre={"tick": ["left"]}, initial={"left": 120_000})
    assert run_spin(net, hash_bits=18) == SpinResult(120_001, 120_000, True)


@needs_spin
def test_an_overflow_names_the_place() -> None:
    net = Net.from_arcs(pre={"t": ["tick"]}, post={"t": ["tick", "count"]}, initial={"tick": 1})
    with pytest.raises(ExportError, match="place 'count' of net 'net' outgrows Promela's byte "
                                          r"\(at most 255 tokens\)"):
        run_spin(net, hash_bits=16)


@needs_spin
def test_a_model_spin_rejects_is_reported(monkeypatch: pytest.MonkeyPatch,
                                          tmp_path: Path) -> None:
    def broken(net: Net, path: Path, *, max_tokens: int | None = None) -> None:
        Path(path).write_text("active proctype x() { garbage++ }\n")

    monkeypatch.setattr(promela_module, "write_promela", broken)
    with pytest.raises(ExportError, match=r"(?s)spin -a failed .*undeclared variable: garbage"):
        run_spin(Net.from_arcs(pre={"t": ["p"]}), workdir=tmp_path)


def test_missing_tools_are_named(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", "")
    with pytest.raises(ExportError, match="'spin' is not on PATH"):
        run_spin(Net.from_arcs(pre={"t": ["p"]}))


def test_pan_counts_in_exponent_notation_are_read() -> None:
    from petriflow.nets.promela import _count

    report = "   14348908 states, stored\n1.4348907e+08 transitions (= stored+matched)\n"
    assert _count(report, "states, stored") == 14_348_908
    assert _count(report, "transitions") == 143_489_070
