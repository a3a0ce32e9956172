"""Structural reductions against the same checks unreduced, in one run, interleaved.

Run ``python benchmarks/bench_reduce.py`` (``--repeats 1 --quick`` for a short look).
Each case is decided by *search* (``structural=False``: depth-first, stubborn-set reduced
and full breadth-first searches, no z3 proof) on the reduced net (``reduce=True``) and on
the net as compiled (``reduce=False``); the two runs alternate ``--repeats`` times and the
best, median and spread (max - min) of the wall times are printed, with the verdict, the
method that decided and the states it stored.  A ratio is printed only where both
decided; where the unreduced check ran out of time the line says so.

Cases:

- PATSY (``examples/patsy.py``) and person following (``examples/person_following.py``):
  deadlock freedom and 1-safety, 30 s each; the structural proofs (the state equation for
  deadlocks, place invariants for 1-safety) are run once too, and must agree.
- fork-join dataflow graphs (``benchmarks/forkjoin.py``): deadlock freedom at width 64,
  10 s.
- fork-join width 8: the reachable markings of the reduced net, counted in full.  They are
  **not** the original's count: every rule keeps the stable markings only (those where
  no fused sequence is half done), so the original's count is larger and is not derived
  from it; the line says so.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from forkjoin import forkjoin

from petriflow.check import Result, check_deadlock, check_safe, explore
from petriflow.check._linear import prove_deadlock_free_by_state_equation
from petriflow.check.reductions import DEADLOCK, reduce_net
from petriflow.check.structural import prove_safe
from petriflow.cli._load import load_nets
from petriflow.nets import Net

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _example(name: str) -> Net:
    ((_, net),) = load_nets(EXAMPLES / name)
    return net


def _timed(run: Callable[[], Result]) -> tuple[float, Result]:
    started = time.perf_counter()
    result = run()
    return time.perf_counter() - started, result


def _figures(times: list[float]) -> str:
    return (f"best {min(times):6.2f} s  median {statistics.median(times):6.2f} s  "
            f"spread {max(times) - min(times):5.2f} s")


def _case(label: str, net: Net, check: Callable[..., Result], timeout: float,
          repeats: int) -> Result:
    reduced_times: list[float] = []
    plain_times: list[float] = []
    reduced = plain = None
    for _ in range(repeats):  # interleaved: load on the machine hits both alike
        t, reduced = _timed(lambda: check(net, structural=False, reduce=True,
                                          timeout=timeout, progress=False))
        reduced_times.append(t)
        t, plain = _timed(lambda: check(net, structural=False, reduce=False,
                                        timeout=timeout, progress=False))
        plain_times.append(t)
    assert reduced is not None and plain is not None
    summary = reduced.details.get("reduction", {})
    print(f"{label}  ({len(net.places)} places, {len(net.transitions)} transitions; "
          f"reduced {summary.get('places')} places, {summary.get('transitions')} "
          f"transitions)")
    for name, r, times in (("reduced  ", reduced, reduced_times),
                           ("unreduced", plain, plain_times)):
        print(f"  {name} {r.verdict.value:<12} {r.stats.method:<22} "
              f"{r.stats.states:>10,} states  {_figures(times)}")
    if not reduced.inconclusive and not plain.inconclusive:
        if reduced.verdict != plain.verdict:
            raise SystemExit(f"{label}: the reduced and unreduced verdicts differ")
        ratio = statistics.median(plain_times) / statistics.median(reduced_times)
        low = min(plain_times) / max(reduced_times)
        print(f"  unreduced / reduced median time: {ratio:.1f}x (worst pairing {low:.1f}x)")
    elif plain.inconclusive and not reduced.inconclusive:
        print(f"  unreduced: inconclusive within {timeout:g} s; reduced decided in "
              f"{statistics.median(reduced_times):.2f} s (median)")
    return reduced


def _agrees(label: str, reduced: Result, proof: Result | None) -> None:
    said = "no proof" if proof is None else proof.verdict.value
    ok = proof is None or reduced.inconclusive or proof.verdict == reduced.verdict
    print(f"  structural proof: {said} -> {'agrees' if ok else 'DISAGREES'}")
    if not ok:
        raise SystemExit(f"{label}: the structural proof and the reduced search disagree")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true",
                        help="shorter timeouts (10 s for the examples, 5 s for fork-join)")
    args = parser.parse_args(argv)
    example_timeout, forkjoin_timeout = (10.0, 5.0) if args.quick else (30.0, 10.0)
    started = time.perf_counter()
    for name in ("patsy.py", "person_following.py"):
        net = _example(name)
        r = _case(f"{net.name}: deadlock", net, check_deadlock, example_timeout, args.repeats)
        _agrees(net.name, r, prove_deadlock_free_by_state_equation(net, timeout=60))
        r = _case(f"{net.name}: safe", net, check_safe, example_timeout, args.repeats)
        _agrees(net.name, r, prove_safe(net, timeout=60))
    _case("forkjoin width 64: deadlock", forkjoin(64), check_deadlock, forkjoin_timeout,
          args.repeats)
    net = forkjoin(8)
    red = reduce_net(net, DEADLOCK)
    space = explore(red.net, timeout=60, progress=False)
    print(f"forkjoin width 8: the reduced net ({len(red.net.places)} places, "
          f"{len(red.net.transitions)} transitions) has {space.states:,} reachable markings"
          f"{'' if space.complete else ' (incomplete)'}; these are NOT the original net's "
          f"count (the reductions keep only the markings where no fused sequence is half "
          f"done, and no counting argument recovers the rest here)")
    print(f"total {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
