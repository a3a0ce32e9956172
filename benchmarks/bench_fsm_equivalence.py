"""FSM equivalence of an n-state FSM and its AFG (``petriflow.equiv``), for growing n.

The FSM is a ring ``q0 -> q1 -> ... -> q(n-1) -> q0`` with a chord ``q0 -> q(n-1)`` (so
that ``q0`` has a choice and is re-entered), translated by petriflow's own construction
(``fsm_to_afg``); figure 7.3's FSM and the fetch-cube machine of figure 4.10 are the last
rows.  Per row: the compiled net's size; the check on the reduced state space (the
default: markings, seconds); for rows up to ``FULL_N``, the same check on the full state
space measured in the same run (markings, seconds) and the speed-up; the peak array
estimate of the reduced check and the process's max RSS so far.

Run: ``python benchmarks/bench_fsm_equivalence.py [MAX_N [FULL_N]]`` (defaults 8 and 3;
the full state space grows about twentyfold per state, since every state node cycles
through its processing concurrently with the others: ring 4 is a million markings and
five minutes).

``python benchmarks/bench_fsm_equivalence.py --missions [ROUNDS [BUDGET]]`` (defaults 3
and 60) measures the fetch-and-delivery *mission* graphs of ``examples/`` instead: ``check
--property fsm-equivalence`` of ``fetch_sdf`` against its FSM (branching and trace) and
``equiv`` of ``fetch_sdf`` against ``fetch_afg`` under ``examples/fetch_delivery.toml``
(trace and branching), each reduced (the default) and unreduced with BUDGET seconds, in
interleaved rounds; it prints best, median and range of the rounds and the verdicts.
"""

from __future__ import annotations

import importlib.util
import resource
import sys
import time
from pathlib import Path

from petriflow.compile import compile_graph, fsm_to_afg
from petriflow.equiv import check_fsm_equivalence
from petriflow.graph import FSM, Graph

FETCH_CUBE = Path(__file__).resolve().parents[1] / "tests" / "check" / "fixtures" / \
    "fetch_cube_fsm.py"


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


def fetch_cube() -> FSM:
    spec = importlib.util.spec_from_file_location("fetch_cube_fsm", FETCH_CUBE)
    if spec is None or spec.loader is None:
        raise SystemExit(f"cannot import {FETCH_CUBE}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    fsm: FSM = module.fsm
    return fsm


def row(fsm: FSM, full: bool) -> None:
    graph = fsm_to_afg(fsm)
    net = compile_graph(graph, colours=True)
    started = time.perf_counter()
    reduced = check_fsm_equivalence(fsm, graph)
    fast = time.perf_counter() - started
    cells = f"{'-':>10} {'-':>8} {'-':>8}"
    if full:
        started = time.perf_counter()
        whole = check_fsm_equivalence(fsm, graph, reduce=False)
        slow = time.perf_counter() - started
        if whole.verdict is not reduced.verdict:
            raise SystemExit(f"{fsm.name}: reduced {reduced.verdict}, full {whole.verdict}")
        cells = f"{whole.stats.states:>10,} {slow:>8.2f} {slow / max(fast, 1e-9):>8.1f}"
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{fsm.name:>10} {len(fsm.states):>2} {len(net.places):>6} {len(net.transitions):>6} "
          f"{reduced.verdict.value:>8} {reduced.stats.states:>9,} {fast:>8.2f} {cells} "
          f"{reduced.stats.peak_bytes / 2**20:>9.1f} {rss:>8.0f}", flush=True)


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def missions(rounds: int, budget: float) -> None:
    """The mission graphs, reduced and unreduced, interleaved (module documentation)."""
    import statistics

    from petriflow.equiv import check_equivalent, load_mapping
    from petriflow.graph import load_graph_file

    sys.path.insert(0, str(EXAMPLES))
    sdf = load_graph_file(str(EXAMPLES / "fetch_delivery_sdf.py")).graph("fetch_sdf")
    afg = load_graph_file(str(EXAMPLES / "fetch_delivery_afg.py")).graph("fetch_afg")
    mapping, _ = load_mapping(EXAMPLES / "fetch_delivery.toml")
    fsm = sdf.fsms["control"]
    checks = {}
    for equivalence in ("trace", "branching"):
        for reduce in (True, False):
            timeout = None if reduce else budget
            how = "reduced" if reduce else f"unreduced, {budget:g} s"
            checks[f"fsm-equivalence {equivalence} ({how})"] = (
                lambda e=equivalence, r=reduce, t=timeout:
                check_fsm_equivalence(fsm, sdf, equivalence=e, reduce=r, timeout=t))
            checks[f"equiv sdf~afg {equivalence} ({how})"] = (
                lambda e=equivalence, r=reduce, t=timeout:
                check_equivalent(sdf, afg, mapping, equivalence=e, reduce=r, timeout=t))
    times: dict[str, list[float]] = {name: [] for name in checks}
    results = {}
    for _ in range(rounds):
        for name, check in checks.items():
            started = time.perf_counter()
            results[name] = check()
            times[name].append(time.perf_counter() - started)
    for name, runs in times.items():
        r = results[name]
        print(f"{name:46} {r.verdict.value:12} best {min(runs):7.2f} s  median "
              f"{statistics.median(runs):7.2f} s  range {max(runs) - min(runs):6.2f} s  "
              f"{r.stats.states:>9,} states", flush=True)


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--missions":
        missions(int(sys.argv[2]) if len(sys.argv) > 2 else 3,
                 float(sys.argv[3]) if len(sys.argv) > 3 else 60.0)
        return
    top = int(sys.argv[1]) if len(sys.argv) > 1 else 8
    full_top = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    print(f"{'fsm':>10} {'n':>2} {'places':>6} {'trans':>6} {'verdict':>8} {'reduced':>9} "
          f"{'red. s':>8} {'full':>10} {'full s':>8} {'speed-up':>8} {'peak MiB':>9} "
          f"{'RSS MiB':>8}")
    for n in range(1, top + 1):
        row(ring(n), n <= full_top)
    row(fig73(), full_top >= 4)
    row(fetch_cube(), False)


if __name__ == "__main__":
    main()
