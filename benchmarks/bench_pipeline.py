"""Pipelined against plain: a 3-stage chain of 20 ms stages that wait without the GIL.

Run with ``python benchmarks/bench_pipeline.py`` (about 25 seconds; ``--quick``: about 8;
``--rounds N``, at least 5; ``--seconds S`` per measurement).  The chain is a source, a
stage and a sink, each sleeping 20 ms in ``time.sleep`` (as a driver waits on hardware:
the GIL is free meanwhile).  Plain (SEMANTICS.md sections 2-3) a message passes all three
before the next one starts, so at most 1 / 60 ms = 16.7 messages/s; pipelined (section 11)
each stage works on its own message, so up to 1 / 20 ms = 50 messages/s.  Target: pipelined
threaded at least 2.5x plain threaded, and close to 50 messages/s.

The contenders run once every round, the order rotating from round to round; each figure
is the best and the median of the rounds with their range, the ratio is taken per round.
A target is ``met`` only when the worst round meets it, ``MISSED`` when even the best round
misses it, and ``not supported by the spread`` in between.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench_runtime import interleave, spread

from petriflow.graph import Graph, node
from petriflow.runtime import Runtime

#: Seconds each stage waits per message.
STAGE = 0.020
#: The ideal rate of the pipelined chain: one message per slowest stage.
IDEAL = 1 / STAGE
TARGET = 2.5


@node
def grab() -> int:
    time.sleep(STAGE)
    return 1


@node
def work(x: int) -> int:
    time.sleep(STAGE)
    return x


@node
def put(x: int) -> None:
    time.sleep(STAGE)


def chain(pipelined: bool) -> Graph:
    g = Graph("chain3", pipelined=pipelined)
    a, b, c = g.add(grab, "grab"), g.add(work, "work"), g.add(put, "put")
    g.connect(a.out, b.x)
    g.connect(b.out, c.x)
    return g


class Contender:
    """One runtime of the chain, kept warm across rounds; ``rate`` is messages/s."""

    def __init__(self, pipelined: bool, scheduler: str) -> None:
        self.rt = Runtime(chain(pipelined), scheduler=scheduler, record=False)  # type: ignore[arg-type]
        self.rt.run(duration=0.2)  # warm up: threads started, the pipeline filled

    def rate(self, seconds: float) -> float:
        before = self.rt.profile()["put"].count
        report = self.rt.run(duration=seconds)
        return (self.rt.profile()["put"].count - before) / report.wall

    def close(self) -> None:
        self.rt.close()


def verdict(values: Sequence[float], meets: Callable[[float], bool]) -> str:
    """``met`` when every round meets the target, ``MISSED`` when none does, else ``not
    supported by the spread``.

    >>> verdict([2.6, 2.7], lambda r: r >= 2.5), verdict([2.4, 2.6], lambda r: r >= 2.5)
    ('met', 'not supported by the spread')
    """
    hits = [meets(v) for v in values]
    if all(hits):
        return "met"
    return "MISSED" if not any(hits) else "not supported by the spread"


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    rounds, seconds = max(args.rounds, 5), args.seconds
    if args.quick:
        seconds = 0.3
    runs = {
        "plain, sequential": Contender(False, "sequential"),
        "plain, threaded": Contender(False, "threaded"),
        "pipelined, sequential": Contender(True, "sequential"),
        "pipelined, threaded": Contender(True, "threaded"),
    }
    try:
        results = interleave({k: (lambda c=c: c.rate(seconds)) for k, c in runs.items()},
                             rounds)
    finally:
        for c in runs.values():
            c.close()
    print(f"3-stage chain, {STAGE * 1000:.0f} ms GIL-free stages, {rounds} interleaved rounds "
          f"of {seconds:g} s (messages/s; ideal plain {1 / (3 * STAGE):.1f}, pipelined "
          f"{IDEAL:.1f})")
    for name, values in results.items():
        print(f"  {name:24s} {spread(values, '{:.1f}')}")
    # a window counts whole messages, one that began before it included
    print(f"  (each figure counts whole messages in a {seconds:g} s window: "
          f"+-{1 / seconds:.1f} messages/s)")
    ratios = [p / q for p, q in zip(results["pipelined, threaded"], results["plain, threaded"],
                                    strict=True)]
    print(f"pipelined / plain, threaded: x{statistics.median(ratios):.2f} (range "
          f"x{min(ratios):.2f}-x{max(ratios):.2f} over {rounds} rounds); target x{TARGET}: "
          f"{verdict(ratios, lambda r: r >= TARGET)}")
    share = [v / IDEAL for v in results["pipelined, threaded"]]
    print(f"pipelined threaded against the ideal {IDEAL:.0f}/s: median "
          f"{statistics.median(share):.0%} (range {min(share):.0%}-{max(share):.0%}); "
          f"at least 90%: {verdict(share, lambda s: s >= 0.9)}")


if __name__ == "__main__":
    main()
