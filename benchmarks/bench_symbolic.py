"""The symbolic (BDD) search against the explicit breadth-first search, in one run.

Run ``python benchmarks/bench_symbolic.py`` (``--quick``: no PATSY mission, one round).
Each case explores one net both ways, alternating ``--repeats`` times, and prints the
best and median wall time with the spread, the markings each found (they must be equal
where both finished, or the run fails) and the ratio of the medians:

- fork-join dataflow graphs (``benchmarks/forkjoin.py``) of width 6, 7 and 8, then 10
  and 12, where the explicit search gets ``--timeout`` seconds and does not finish;
- the person-following and the PATSY mission graphs, on the nets reduced for 1-safety
  and for deadlocks (``petriflow.check.reductions``), as ``check`` searches them (the
  PATSY mission once, its symbolic search with four times the timeout).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from forkjoin import forkjoin

from petriflow.check import explore
from petriflow.check.reductions import DEADLOCK, SAFE, reduce_net
from petriflow.check.symbolic import symbolic_explore
from petriflow.cli._load import load_nets
from petriflow.nets import Net

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _figures(times: list[float]) -> str:
    return (f"best {min(times):7.2f} s  median {statistics.median(times):7.2f} s  "
            f"spread {max(times) - min(times):6.2f} s")


def _case(label: str, net: Net, timeout: float, repeats: int,
          symbolic_timeout: float | None = None) -> None:
    sym_times: list[float] = []
    exp_times: list[float] = []
    sym = exp = None
    for _ in range(repeats):  # interleaved: load on the machine hits both alike
        started = time.perf_counter()
        sym = symbolic_explore(net, timeout=symbolic_timeout or timeout)
        sym_times.append(time.perf_counter() - started)
        started = time.perf_counter()
        exp = explore(net, timeout=timeout, progress=False)
        exp_times.append(time.perf_counter() - started)
    assert sym is not None
    print(f"{label} ({len(net.places)} places, {len(net.transitions)} transitions)")
    print(f"  symbolic {'complete' if sym.complete else 'stopped ':<9} {sym.states:>22,} "
          f"markings  {_figures(sym_times)}  ({sym.rounds} rounds, {sym.nodes:,} BDD nodes"
          f"{'' if sym.safe is not False else ', NOT 1-safe'})")
    assert exp is not None
    print(f"  explicit {'complete' if exp.complete else 'stopped ':<9} {exp.states:>22,} "
          f"markings  {_figures(exp_times)}")
    if sym.complete and exp.complete:
        if sym.states != exp.states:
            raise SystemExit(f"{label}: the symbolic and the explicit counts differ")
        ratio = statistics.median(exp_times) / statistics.median(sym_times)
        print(f"  explicit / symbolic median time: {ratio:.1f}x (worst pairing "
              f"{min(exp_times) / max(sym_times):.1f}x); the counts agree")
    elif sym.complete:
        print(f"  explicit: inconclusive within {timeout:g} s; symbolic counted them all")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else args.repeats
    started = time.perf_counter()
    for width in (6, 7, 8):
        _case(f"forkjoin width {width}", forkjoin(width), args.timeout, repeats)
    for width in (10, 12):
        _case(f"forkjoin width {width}", forkjoin(width), args.timeout, 1)
    names = ["person_following.py"] + ([] if args.quick else ["patsy_mission.py"])
    for name in names:
        ((_, net),) = load_nets(EXAMPLES / name)
        for goal in (SAFE, DEADLOCK):
            red = reduce_net(net, goal)
            big = name == "patsy_mission.py"
            _case(f"{net.name} reduced for {goal}", red.net, args.timeout,
                  1 if big else repeats, 4 * args.timeout if big else None)
    print(f"total {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
