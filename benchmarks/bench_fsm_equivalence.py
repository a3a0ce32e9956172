"""FSM equivalence of an n-state FSM and its AFG (``petriflow.equiv``), for growing n.

The FSM is a ring ``q0 -> q1 -> ... -> q(n-1) -> q0`` with a chord ``q0 -> q(n-1)`` (so
that ``q0`` has a choice and is re-entered), translated by petriflow's own construction
(``fsm_to_afg``); figure 7.3's FSM is the last row.  Per row: the compiled net's size,
its reachable markings, the time of the whole check (branching bisimulation and the
activity invariant), the time of the plain exploration of the same net measured in the
same run (the baseline: ``check / explore`` is what the equivalence adds), the explorer's
own peak array estimate and the process's max RSS so far.

Run: ``python benchmarks/bench_fsm_equivalence.py [MAX_N]`` (default 4; each state
multiplies the markings by about twenty, since every state node cycles through its
processing concurrently with the others).
"""

from __future__ import annotations

import resource
import sys
import time

from petriflow.check import explore
from petriflow.compile import compile_graph, fsm_to_afg
from petriflow.equiv import check_fsm_equivalence
from petriflow.graph import FSM, Graph


def ring(n: int) -> FSM:
    fsm = Graph("spec").fsm(f"ring{n}", states=[f"q{i}" for i in range(n)], initial="q0")
    for i in range(n):
        fsm.transition(f"q{i}", f"q{(i + 1) % n}")
    if n > 2:
        fsm.transition("q0", f"q{n - 1}", name="chord")
    return fsm


def fig73() -> FSM:
    fsm = Graph("fig73_spec").fsm("fig73", states=["s0", "S1", "S2", "Sq"], initial="s0")
    fsm.transition("s0", "S1", name="d0")
    fsm.transition("S1", "S2", name="d2")
    fsm.transition("S1", "Sq", name="d3")
    fsm.transition("S2", "Sq", name="d4")
    return fsm


def row(fsm: FSM) -> None:
    graph = fsm_to_afg(fsm)
    net = compile_graph(graph, colours=True)
    started = time.perf_counter()
    space = explore(net, progress=False)
    explored = time.perf_counter() - started
    started = time.perf_counter()
    result = check_fsm_equivalence(fsm, graph)
    checked = time.perf_counter() - started
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{fsm.name:>7} {len(fsm.states):>2} {len(graph.nodes):>5} "
          f"{len(net.places):>6} {len(net.transitions):>6} {space.states:>10,} "
          f"{result.verdict.value:>8} {checked:>8.2f} {explored:>8.2f} "
          f"{checked / max(explored, 1e-9):>7.1f} {result.stats.peak_bytes / 2**20:>9.1f} "
          f"{rss:>8.0f}", flush=True)


def main() -> None:
    top = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    print(f"{'fsm':>7} {'n':>2} {'nodes':>5} {'places':>6} {'trans':>6} {'markings':>10} "
          f"{'verdict':>8} {'check s':>8} {'expl. s':>8} {'ratio':>7} {'peak MiB':>9} "
          f"{'RSS MiB':>8}")
    for n in range(1, top + 1):
        row(ring(n))
    row(fig73())


if __name__ == "__main__":
    main()
