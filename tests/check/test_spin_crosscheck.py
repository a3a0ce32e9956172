"""The explorer and the deadlock checkers against spin, net by net.

For each net: ``explore(net)`` must count as many reachable markings and firings as spin's
``pan`` on the Promela model of the same net, and the deadlock answers of the full search,
the stubborn-set reduced search and spin (an invalid end state) must agree.  The nets are
the small MCC models, random 1-safe nets and compiled dataflow graphs (the examples and
fork-join pipelines).  Skipped without spin and a C compiler (CI installs them).

Each spin run compiles a ``pan`` (seconds on a busy machine), so the default run keeps one
net of each kind that matters (a deadlock, none, the colour level, activity and a
sub-graph); ``pytest -m slow`` adds the others and more random nets.
"""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path
from types import ModuleType

import pytest
from hypothesis import HealthCheck, given, settings

from petriflow.check import check_deadlock, explore, find_deadlock_por
from petriflow.compile import compile_graph
from petriflow.graph import load_graphs
from petriflow.nets import Net, enabled
from petriflow.nets.pnml import read_pnml
from petriflow.nets.promela import run_spin
from tests.conftest import NO_SPIN, MccModel
from tests.properties.strategies import safe_nets

pytestmark = pytest.mark.skipif(
    shutil.which("spin") is None or shutil.which("cc") is None,
    reason=NO_SPIN,
)

REPO = Path(__file__).resolve().parents[2]
SMALL_MCC = ["Angiogenesis-PT-01", "ShieldRVt-PT-001A",
             *(pytest.param(m, marks=pytest.mark.slow)
               for m in ("ERK-PT-000001", "Raft-PT-02", "Sudoku-PT-AN01"))]
#: The compiled graphs the default run checks; ``-m slow`` checks all of them.
QUICK_GRAPHS = ("figure_3_17-forced", "pipeline", "forkjoin-3x1-colours")


def _forkjoin_module() -> ModuleType:
    spec = importlib.util.spec_from_file_location("forkjoin", REPO / "benchmarks" / "forkjoin.py")
    if spec is None or spec.loader is None:
        raise AssertionError("benchmarks/forkjoin.py cannot be imported")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def compiled_graphs() -> dict[str, Net]:
    """Compiled dataflow graphs, flow and colour level, with and without a deadlock."""
    fj = _forkjoin_module()
    nets = {f"forkjoin-{w}x{d}": fj.forkjoin(w, d) for w, d in ((1, 1), (3, 1), (2, 3))}
    nets["forkjoin-3x1-colours"] = compile_graph(fj.forkjoin_graph(3), colours=True)
    for example in ("figure_3_17", "pipeline", "hybrid"):
        (name, graph), = load_graphs(REPO / "examples" / f"{example}.py")
        nets[name] = compile_graph(graph, colours=True)
        nets[f"{name}-flow"] = compile_graph(graph)
    (name, graph), = load_graphs(REPO / "examples" / "figure_3_17.py")
    nets[f"{name}-forced"] = compile_graph(graph, colours=True, pruning={"relay": True})
    return nets


GRAPHS = compiled_graphs()


def agree_with_spin(net: Net, hash_bits: int = 22) -> bool:
    """Assert that explorer, both deadlock searches and spin agree; spin's deadlock answer."""
    space = explore(net, progress=False)
    spin = run_spin(net, hash_bits=hash_bits)
    assert space.complete
    assert (space.states, space.edges) == (spin.states, spin.transitions), net.name
    full = check_deadlock(net, por=False, terminal=(), progress=False)
    reduced = find_deadlock_por(net)
    assert full.violated == reduced.violated == spin.deadlock == (space.deadlocks > 0), net.name
    if full.violated:
        if full.trace is None or reduced.trace is None:
            raise AssertionError("a violated deadlock answer without a trace")
        assert enabled(net, full.trace.final) == enabled(net, reduced.trace.final) == ()
        assert len(full.trace) <= len(reduced.trace)
    return spin.deadlock


@pytest.mark.parametrize("model", SMALL_MCC)
def test_small_mcc_models(model: str, mcc_models: dict[str, MccModel]) -> None:
    known = mcc_models[model]
    net = read_pnml(known.path)
    assert agree_with_spin(net) == known.deadlock
    assert explore(net, progress=False).states == known.states


@pytest.mark.parametrize("name", [n if n in QUICK_GRAPHS else pytest.param(
    n, marks=pytest.mark.slow) for n in GRAPHS])
def test_compiled_graphs(name: str) -> None:
    assert agree_with_spin(GRAPHS[name]) == name.endswith("-forced")


_RANDOM = safe_nets(max_components=4, max_component_places=3, max_transitions=6)


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_RANDOM)
def test_random_safe_nets(net: Net) -> None:
    agree_with_spin(net, hash_bits=16)


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_RANDOM)
def test_many_random_safe_nets(net: Net) -> None:
    agree_with_spin(net, hash_bits=16)
