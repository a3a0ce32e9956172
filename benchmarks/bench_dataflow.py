"""The checker on compiled dataflow graphs: fork-join pipelines of growing width.

For each width ``w`` of :func:`forkjoin.forkjoin` (a camera, a fork into ``w`` one-stage
branches, a join, a sink; compiled by petriflow, 1-safe):

- full exploration: petriflow's :func:`~petriflow.check.explore` states per second against
  spin's ``pan`` on the Promela model of the same net in the same run (``-O2 -DSAFETY
  -DNOREDUCE``, pan's own elapsed time; see ``bench_explore.py``), and the ratio
  ours / spin (target: >= 1.0); each side's fastest of three runs (one at width 7);
- states explored with and without stubborn sets: the full state space against
  :func:`~petriflow.check.find_deadlock_por`'s reduced one, and the reduction factor;
- for the widths too wide to explore in full, the reduced search alone; the width-16
  deadlock-freedom proof (``check_deadlock(net, por=True)``, target: under 10 s) and the
  structural proof (:func:`~petriflow.check.prove_deadlock_free`, siphons and traps) that
  ``petriflow check`` tries first.

    python benchmarks/bench_dataflow.py           # widths 3-7 in full (about a minute)
    python benchmarks/bench_dataflow.py --quick   # widths 3-6 in full
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from bench_explore import spin_rate  # noqa: E402
from forkjoin import forkjoin  # noqa: E402

from petriflow.check import (  # noqa: E402
    check_deadlock,
    explore,
    find_deadlock_por,
    prove_deadlock_free,
)


def full_row(width: int, repeat: int) -> dict[str, object]:
    """Full exploration against spin, and the stubborn-set reduction, at one width.

    Each side runs ``repeat`` times and keeps its fastest run: on a shared machine the
    other loads only ever slow a run down.
    """
    net = forkjoin(width)
    space = min((explore(net, progress=False) for _ in range(repeat)), key=lambda s: s.seconds)
    ours = space.states / space.seconds
    reduced = find_deadlock_por(net)
    row: dict[str, object] = {
        "width": width, "places": len(net.places), "transitions": len(net.transitions),
        "states": space.states, "seconds": round(space.seconds, 3), "states_per_s": round(ours),
        "por_states": reduced.stats.states, "por_seconds": round(reduced.stats.seconds, 4),
        "reduction": round(space.states / reduced.stats.states, 1),
    }
    line = (f"width {width:2}  {space.states:>10,} states  ours {ours:>10,.0f}/s "
            f"({space.seconds:6.2f} s)")
    runs = [spin_rate(net, 24) for _ in range(repeat)]
    spin = None if runs[0] is None else min(runs, key=lambda r: r[1] if r else 0.0)
    if spin is None:
        line += "  spin: not installed"
    else:
        spin_states, spin_seconds, _ = spin
        theirs = spin_states / max(spin_seconds, 1e-3)
        row.update(spin_states=spin_states, spin_seconds=round(spin_seconds, 3),
                   spin_states_per_s=round(theirs), ratio=round(ours / theirs, 2))
        same = "" if spin_states == space.states else f" (spin counted {spin_states:,})"
        line += (f"  spin {theirs:>10,.0f}/s ({spin_seconds:6.2f} s)  ratio "
                 f"{ours / theirs:5.2f}{same}")
    line += f"  | stubborn sets {reduced.stats.states:>5,} states ({row['reduction']}x fewer)"
    print(line, flush=True)
    return row


def reduced_row(width: int) -> dict[str, object]:
    """The deadlock-freedom proofs at a width too wide for the full search."""
    net = forkjoin(width)
    start = time.perf_counter()
    result = check_deadlock(net, por=True, progress=False)
    por_seconds = time.perf_counter() - start
    start = time.perf_counter()
    proof = prove_deadlock_free(net)
    structural_seconds = time.perf_counter() - start
    if not result.holds:
        raise AssertionError(f"fork-join width {width} is not proved deadlock-free: {result}")
    row: dict[str, object] = {
        "width": width, "places": len(net.places), "transitions": len(net.transitions),
        "por_verdict": result.verdict.value, "por_states": result.stats.states,
        "por_seconds": round(por_seconds, 4),
        "structural_verdict": None if proof is None else proof.verdict.value,
        "structural_seconds": round(structural_seconds, 3),
    }
    print(f"width {width:2}  deadlock-free by stubborn sets: {result.stats.states:,} states in "
          f"{por_seconds:.3f} s (target < 10 s); structural proof "
          f"{'holds' if proof is not None and proof.holds else 'none'} in "
          f"{structural_seconds:.2f} s", flush=True)
    return row


def main(quick: bool) -> None:
    # pan reports its time in hundredths of a second, so the ratio means little below
    # width 5; the small widths are there for the reduction factor.
    rows = [full_row(w, 3) for w in range(3, 7)]
    if not quick:
        rows.append(full_row(7, 1))
    rows += [reduced_row(w) for w in (8, 16, 32)]
    print(json.dumps(rows))


if __name__ == "__main__":
    main("--quick" in sys.argv[1:])
