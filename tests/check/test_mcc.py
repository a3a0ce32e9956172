"""The explorer against the published answers of the Model Checking Contest nets.

States, edges, the largest token count and the deadlock answer must equal ``known.csv``
exactly.  Referendum-PT-0015 (14.3 million states) is marked slow; Kanban-PT-02000 (about
2.9e33 states) must end inconclusive within a small budget, with the numbers it reached.
"""

from __future__ import annotations

from typing import Any

import pytest

from petriflow.check import check_deadlock, explore
from petriflow.nets import fire_sequence
from petriflow.nets.pnml import read_pnml

SMALL = ["Angiogenesis-PT-01", "ERK-PT-000001", "Raft-PT-02", "ShieldRVt-PT-001A",
         "Sudoku-PT-AN01"]


def _check_model(model: Any) -> None:
    net = read_pnml(model.path)
    assert (len(net.places), len(net.transitions)) == (model.places, model.transitions)
    space = explore(net, progress=False)
    assert space.complete and space.reason is None
    assert space.states == model.states
    assert space.edges == model.state_edges
    assert space.max_tokens == model.max_tokens_in_place
    assert (space.deadlocks > 0) is model.deadlock
    result = check_deadlock(net, por=False)
    assert result.violated is model.deadlock and result.holds is not model.deadlock
    if result.trace is not None:
        assert fire_sequence(net, result.trace.transitions) == result.trace.final


@pytest.mark.parametrize("name", SMALL)
def test_small_models_match_known_answers(name: str, mcc_models: dict[str, Any]) -> None:
    _check_model(mcc_models[name])


def test_every_known_model_is_covered(mcc_models: dict[str, Any]) -> None:
    assert set(mcc_models) == {*SMALL, "Referendum-PT-0015", "Kanban-PT-02000"}


@pytest.mark.slow
def test_referendum_full_state_space(mcc_models: dict[str, Any]) -> None:
    _check_model(mcc_models["Referendum-PT-0015"])


def test_kanban_is_inconclusive_within_a_budget(mcc_models: dict[str, Any]) -> None:
    model = mcc_models["Kanban-PT-02000"]
    net = read_pnml(model.path)
    space = explore(net, max_states=20_000, progress=False)
    assert not space.complete and space.states == 20_000 and space.edges > 0
    assert space.reason is not None and "max_states=20000" in space.reason
    assert space.bounded is None and space.max_tokens == model.max_tokens_in_place
    result = check_deadlock(net, por=False, max_states=20_000)
    assert result.inconclusive and result.stats.states == 20_000
