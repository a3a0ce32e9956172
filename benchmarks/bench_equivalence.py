"""Time and memory of the three equivalence checks on LTSs of growing size.

Run ``python benchmarks/bench_equivalence.py`` (``--sizes 1000,10000`` to choose the sizes,
``--checks branching,trace`` to choose the checks).  Every measurement runs in a fresh
subprocess so that its peak resident memory (``ru_maxrss``) is its own; the figure printed
is that peak minus the resident memory once the two LTSs are built.  The baseline, measured
in the same subprocess, is building the two LTSs (``LTS(...)`` sorts and deduplicates the
transitions); ``ratio`` is check time over baseline time, and ``us/tr`` the check time per
transition of both sides.

A family is a function ``n -> (left, right)`` in :data:`FAMILIES`; add one there (the FSM
against AFG comparison joins when the compiler lands).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from petriflow.check import (
    LTS,
    Result,
    branching_bisimilar,
    trace_equivalent,
    weakly_bisimilar,
)

Arrays = tuple[int, np.ndarray, np.ndarray, np.ndarray]


def _lts(arrays: Arrays, labels: tuple[str, ...] = ("tau", "a", "b")) -> LTS:
    n, src, lab, dst = arrays
    return LTS(n, 0, src, lab, dst, labels)


def _ring(n: int, *, closed: bool, detours: bool, last: int = 1) -> Arrays:
    """States 0..n-1 joined by ``a`` (the last step labelled ``last``), closed into a cycle
    or left as a chain; with ``detours`` every main state also has an inert ``tau`` to a
    side state that does the same ``a`` step."""
    steps = n if closed else n - 1
    i = np.arange(steps, dtype=np.int64)
    nxt = (i + 1) % n
    lab = np.ones(steps, dtype=np.int64)
    lab[-1] = last
    src, labs, dst = [i], [lab], [nxt]
    total = n
    if detours:
        side = n + i
        src += [i, side]
        labs += [np.zeros(steps, dtype=np.int64), lab]
        dst += [side, nxt]
        total = n + steps
    return total, np.concatenate(src), np.concatenate(labs), np.concatenate(dst)


def cycle_with_detours(n: int) -> tuple[Arrays, Arrays]:
    """An ``a``-cycle of n states with a tau detour at each, against the plain cycle."""
    return _ring(n, closed=True, detours=True), _ring(n, closed=True, detours=False)


def chain_with_detours(n: int) -> tuple[Arrays, Arrays]:
    """An ``a``-chain of n states with tau detours, against the plain chain: every state is
    told apart from the others by its distance to the end, so refinement splits n times."""
    return _ring(n, closed=False, detours=True), _ring(n, closed=False, detours=False)


def chain_differs_at_end(n: int) -> tuple[Arrays, Arrays]:
    """Two chains with detours whose last step differs (``a`` against ``b``): the shortest
    distinguishing trace has n-1 labels."""
    return (
        _ring(n, closed=False, detours=True),
        _ring(n, closed=False, detours=True, last=2),
    )


FAMILIES: dict[str, Callable[[int], tuple[Arrays, Arrays]]] = {
    "cycle+detours": cycle_with_detours,
    "chain+detours": chain_with_detours,
    "chain-differs": chain_differs_at_end,
}
CHECKS: dict[str, Callable[[LTS, LTS], Result]] = {
    "branching": branching_bisimilar,
    "weak": weakly_bisimilar,
    "trace": trace_equivalent,
}


def _rss() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def measure(family: str, n: int, check: str) -> dict[str, object]:
    """One measurement, in this process."""
    left_arrays, right_arrays = FAMILIES[family](n)
    started = time.perf_counter()
    left, right = _lts(left_arrays), _lts(right_arrays)
    baseline = time.perf_counter() - started
    before = _rss()
    started = time.perf_counter()
    result = CHECKS[check](left, right)
    seconds = time.perf_counter() - started
    trace = result.details.get("trace", ())
    return {
        "transitions": left.n_transitions + right.n_transitions,
        "baseline": baseline,
        "seconds": seconds,
        "extra_bytes": max(_rss() - before, 0),
        "verdict": result.verdict.value,
        "trace_length": len(trace) if isinstance(trace, tuple) else 0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", default="1000,10000,100000")
    parser.add_argument("--checks", default=",".join(CHECKS))
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--one", nargs=3, metavar=("FAMILY", "N", "CHECK"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        family, n, check = args.one
        print(json.dumps(measure(family, int(n), check)))
        return
    header = (
        f"{'family':<15} {'n':>8} {'check':<10} {'transitions':>11} {'verdict':<9} "
        f"{'trace':>6} {'seconds':>8} {'us/tr':>7} {'ratio':>7} {'MiB':>7}"
    )
    print(header)
    print("-" * len(header))
    for family in args.families.split(","):
        for n in (int(x) for x in args.sizes.split(",")):
            for check in args.checks.split(","):
                out = subprocess.run(
                    [sys.executable, __file__, "--one", family, str(n), check],
                    capture_output=True, text=True, check=True,
                )
                row = json.loads(out.stdout)
                print(
                    f"{family:<15} {n:>8} {check:<10} {row['transitions']:>11} "
                    f"{row['verdict']:<9} {row['trace_length']:>6} {row['seconds']:>8.2f} "
                    f"{1e6 * row['seconds'] / row['transitions']:>7.2f} "
                    f"{row['seconds'] / max(row['baseline'], 1e-9):>7.1f} "
                    f"{row['extra_bytes'] / 2**20:>7.1f}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
