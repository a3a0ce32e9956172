"""The default deadlock check against each of its methods alone, on the nets of benchmarks/.

For each net, in interleaved rounds (every mode once per round, so that a change in the
machine's load hits all modes alike):

* ``default``: ``check_deadlock(net, structural=True)``, what ``petriflow check --property
  deadlock`` runs (the portfolio under one budget, shortening included);
* ``full``: the full breadth-first search alone (``por=False, dfs=False,
  symbolic=False, reduce=False``);
* ``stubborn``: the vectorised stubborn-set breadth-first search alone;
* ``dfs``: the depth-first search along stubborn sets alone.

Each mode gets the same ``--timeout``, and is timed by the wall clock around the call (its
set-up included).  The table gives per mode the best and median wall time over the rounds
(with the spread, max - min) and its verdict; then the ratio of the default's median to
the best single mode's median (``ratio``; the target is <= 1.2) with their difference in
milliseconds (where the best mode takes a millisecond, the ratio is the check's fixed
cost: its budget, its tables, its records), and whether the default was inconclusive
where a single mode answered.  ``time to verdict`` is when the default
knew the verdict: a violation found depth-first is known before its trace is shortened,
and the check says when (``details["found_after"]``; the sum of its runs' seconds would
not do, since the depth-first search's slices make one run).  Last, states/s of the
stubborn-set search against the full one on nets both complete.

    python benchmarks/bench_portfolio.py [--rounds 3] [--timeout 10] [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import forkjoin as FJ  # noqa: E402
from deepdeadlock import deep_deadlock  # noqa: E402
from philosophers import philosophers  # noqa: E402

from petriflow.check import Result, check_deadlock  # noqa: E402
from petriflow.check._dfs import DepthFirst  # noqa: E402
from petriflow.check._stubborn_bfs import reduced_search  # noqa: E402
from petriflow.nets import Net  # noqa: E402
from petriflow.nets.pnml import read_pnml  # noqa: E402

Mode = Callable[[Net, float], tuple[str, float, int]]


def _verdict(r: Result) -> str:
    return r.verdict.value


def default(net: Net, timeout: float) -> tuple[str, float, int]:
    started = time.monotonic()
    r = check_deadlock(net, structural=True, timeout=timeout, progress=False)
    # A violation was known when it was found (before its trace was shortened): the
    # check says when, in details["found_after"]; anything else at the end.
    found = r.details.get("found_after") if r.violated else None
    known = found if isinstance(found, float) else time.monotonic() - started
    return _verdict(r), known, r.stats.states


def full(net: Net, timeout: float) -> tuple[str, float, int]:
    started = time.monotonic()
    r = check_deadlock(net, por=False, dfs=False, symbolic=False, reduce=False,
                       timeout=timeout, progress=False)
    return _verdict(r), time.monotonic() - started, r.stats.states


def stubborn(net: Net, timeout: float) -> tuple[str, float, int]:
    started = time.monotonic()
    r = reduced_search(net, timeout=timeout)
    return _verdict(r), time.monotonic() - started, r.stats.states


def dfs(net: Net, timeout: float) -> tuple[str, float, int]:
    started = time.monotonic()
    search = DepthFirst(net, "deadlock", reduced=True)
    search.run(time.monotonic() + timeout)
    verdict = ("violated" if search.trace is not None else "holds" if search.complete
               else "inconclusive")
    return verdict, time.monotonic() - started, search.states


MODES: dict[str, Mode] = {"full": full, "stubborn": stubborn, "dfs": dfs}


def nets(quick: bool) -> list[Net]:
    out = [philosophers(10), philosophers(12), FJ.forkjoin(6), FJ.forkjoin(8), deep_deadlock(0)]
    if not quick:
        out += [read_pnml(p) for p in sorted((HERE / "mcc").glob("*.pnml"))]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=10.0)
    parser.add_argument("--quick", action="store_true", help="skip the MCC nets")
    args = parser.parse_args()
    print(f"{'net':<22} {'mode':<9} {'verdict':<12} {'best s':>8} {'median s':>9} "
          f"{'spread':>7} {'states':>10}")
    rates: list[tuple[str, float, float]] = []
    for net in nets(args.quick):
        times: dict[str, list[float]] = {m: [] for m in ("default", *MODES)}
        totals: list[float] = []
        verdicts: dict[str, str] = {}
        states: dict[str, int] = {}
        for _ in range(args.rounds):
            started = time.monotonic()
            verdict, known, n = default(net, args.timeout)
            totals.append(time.monotonic() - started)
            times["default"].append(known)
            verdicts["default"], states["default"] = verdict, n
            for name, mode in MODES.items():
                verdict, seconds, n = mode(net, args.timeout)
                times[name].append(seconds)
                verdicts[name], states[name] = verdict, n
        for name, ts in times.items():
            print(f"{net.name:<22} {name:<9} {verdicts[name]:<12} {min(ts):8.3f} "
                  f"{statistics.median(ts):9.3f} {max(ts) - min(ts):7.3f} {states[name]:>10,}")
        answered = [m for m in MODES if verdicts[m] != "inconclusive"]
        if answered:
            best = min(answered, key=lambda m: statistics.median(times[m]))
            ratio = statistics.median(times["default"]) / max(statistics.median(times[best]),
                                                               1e-9)
            total = statistics.median(totals) / max(statistics.median(times[best]), 1e-9)
            starved = verdicts["default"] == "inconclusive"
            extra = 1e3 * (statistics.median(times["default"]) - statistics.median(times[best]))
            print(f"{net.name:<22} ratio default/{best} = {ratio:.2f} (time to verdict, "
                  f"{extra:+.1f} ms), {total:.2f} (whole check, shortening included)"
                  f"{'  INCONCLUSIVE where ' + best + ' answered' if starved else ''}")
        if verdicts["full"] == verdicts["stubborn"] == "holds" or (
                verdicts["full"] != "inconclusive" and verdicts["stubborn"] != "inconclusive"):
            full_rate = states["full"] / max(statistics.median(times["full"]), 1e-9)
            red_rate = states["stubborn"] / max(statistics.median(times["stubborn"]), 1e-9)
            rates.append((net.name, red_rate, full_rate))
        print()
    print("stubborn-set search states/s against the full search (median times):")
    for name, red, fullr in rates:
        print(f"  {name:<22} stubborn {red:>12,.0f}  full {fullr:>12,.0f}  "
              f"ratio {red / max(fullr, 1e-9):.2f}")


if __name__ == "__main__":
    main()
