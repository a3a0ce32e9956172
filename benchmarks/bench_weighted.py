"""Full-exploration speed on weighted nets with unsafe places, against spin in the same run.

The nets are ``satellite.memory(cells, users)`` (weights 1-3, places holding up to
``cells`` tokens; a positive place invariant bounds them, so the explorer packs their
counts into bit fields and skips the covering test) and its ``guarded`` variant, which no
invariant bounds: there the explorer keeps int64 counts and runs its covering test to the
end.  For each net, petriflow's :func:`~petriflow.check.explore` and spin's ``pan`` (the
pipeline of ``bench_explore.spin_rate``: ``write_promela``, ``spin -a``, ``cc -O2 -DSAFETY
-DNOREDUCE``, ``pan -n -c0``; compiling is not timed) run in turn, ``--repeat`` times,
interleaved.  States/s of each are printed as best and median, and the ratio ours/spin as
the ratio of the medians with the range of per-round ratios beside it.

    python benchmarks/bench_weighted.py             # three sizes, 3 rounds (a few minutes)
    python benchmarks/bench_weighted.py --quick     # the smallest size, 3 rounds
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from bench_explore import spin_rate  # noqa: E402
from satellite import memory  # noqa: E402

from petriflow.check import explore  # noqa: E402
from petriflow.nets import Net  # noqa: E402


def rounds(net: Net, repeat: int, hash_bits: int) -> None:
    ours: list[float] = []
    spin: list[float] = []
    states = method = None
    for _ in range(repeat):
        space = explore(net, progress=False)
        states, method = space.states, space.method
        ours.append(space.states / space.seconds)
        if shutil.which("spin") and shutil.which("cc"):
            got = spin_rate(net, hash_bits)
            if got is None:
                raise RuntimeError("spin vanished during the run")
            spin_states, seconds, _wall = got
            if spin_states != space.states:
                raise RuntimeError(f"spin counted {spin_states:,} states of {net.name}, "
                                   f"petriflow {space.states:,}")
            # pan reports its time in hundredths: a run under 10 ms is not resolved.
            spin.append(spin_states / max(seconds, 0.01))
    line = (f"{net.name:24} {states:>10,} states ({method:6})  ours best {max(ours):>10,.0f}/s "
            f"median {statistics.median(ours):>10,.0f}/s")
    if not spin:
        print(line + "  spin: not installed")
        return
    per_round = [a / b for a, b in zip(ours, spin, strict=True)]
    print(line + f"  spin best {max(spin):>10,.0f}/s median {statistics.median(spin):>10,.0f}/s"
          f"  ratio {statistics.median(ours) / statistics.median(spin):5.2f}"
          f" (rounds {min(per_round):.2f}-{max(per_round):.2f})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    sizes = [(20, 3)] if args.quick else [(20, 3), (40, 3), (12, 5)]
    for cells, users in sizes:
        rounds(memory(cells, users), args.repeat, 24)
    cells, users = sizes[0]
    rounds(memory(cells, users, guarded=True), args.repeat, 24)


if __name__ == "__main__":
    main()
