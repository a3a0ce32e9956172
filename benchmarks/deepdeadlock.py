"""A seeded net whose only dead markings lie more than 500 steps deep in a space of over 10^7.

The shape of Angiogenesis-PT-05's problem for a breadth-first search (a deadlock at depth
721 that spin finds after 756 states) in a net small enough to generate in milliseconds:

* a **worker** walks a path of ``length`` stages; at each stage it may take the next step
  or, at randomly chosen stages, a detour that leads back to the same stage; at other
  randomly chosen stages its step waits until a chosen noise counter is at zero (it reads
  that counter's place 0), so the walk interleaves with the noise;
* ``counters`` **noise** processes, each a cycle of ``size`` places, step freely while the
  place ``alive`` is marked (they read it), which multiplies the space by ``size **
  counters``;
* at the end of the path, ``finish`` consumes ``alive``: the worker is done and every noise
  step is disabled, so the marking is dead.  Nothing else is dead (the worker can always
  move, and so can the noise while ``alive`` holds), so every dead marking is at least
  ``length + 1`` steps deep.

``deep_deadlock(seed)`` with the defaults has 520 stages and six counters of 16 places:
over 16.7 million noise states times the worker's 520-odd positions, the first dead marking
more than 520 steps deep.

    python benchmarks/deepdeadlock.py [SEED]    # print the net's size and check it
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from petriflow.nets import Net, NetBuilder

__all__ = ["deep_deadlock"]


def deep_deadlock(seed: int = 0, *, length: int = 520, counters: int = 6, size: int = 16,
                  detours: float = 0.2, waits: float = 0.05) -> Net:
    """The deep-deadlock net for ``seed`` (see the module docstring for the shape)."""
    if length < 1 or counters < 1 or size < 2:
        raise ValueError(f"length={length}, counters={counters}, size={size}: give a length "
                         f"and counters >= 1 and a size >= 2")
    rng = random.Random(seed)
    b = NetBuilder(f"DeepDeadlock-{seed}")
    b.place("alive", tokens=1)
    for i in range(length + 1):
        b.place(f"stage_{i}", tokens=1 if i == 0 else 0)
    for j in range(counters):
        for k in range(size):
            b.place(f"noise_{j}_{k}", tokens=1 if k == 0 else 0)
    for i in range(length):
        b.transition(f"step_{i}")
        b.arc(f"stage_{i}", f"step_{i}")
        b.arc(f"step_{i}", f"stage_{i + 1}")
        if rng.random() < waits:
            b.read_arc(f"noise_{rng.randrange(counters)}_0", f"step_{i}")
        if rng.random() < detours:
            b.place(f"aside_{i}")
            b.transition(f"detour_{i}")
            b.arc(f"stage_{i}", f"detour_{i}")
            b.arc(f"detour_{i}", f"aside_{i}")
            b.transition(f"back_{i}")
            b.arc(f"aside_{i}", f"back_{i}")
            b.arc(f"back_{i}", f"stage_{i}")
    # Declared before the noise: a depth-first search tries transitions in index order,
    # as spin tries a process's statements in order, and finds the end as soon as it gets
    # there (declared last, it would first walk the whole noise space at the last stage).
    b.transition("finish")
    b.arc(f"stage_{length}", "finish")
    b.arc("alive", "finish")
    for j in range(counters):
        for k in range(size):
            name = f"tick_{j}_{k}"
            b.transition(name)
            b.arc(f"noise_{j}_{k}", name)
            b.arc(name, f"noise_{j}_{(k + 1) % size}")
            b.read_arc("alive", name)
    return b.build()


if __name__ == "__main__":
    import time

    from petriflow.check import check_deadlock

    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 0
    net = deep_deadlock(seed)
    started = time.monotonic()
    result = check_deadlock(net, structural=True, progress=False)
    took = time.monotonic() - started
    trace = result.trace
    print(f"{net!r}: {result.verdict.value} by {result.stats.method} in {took:.2f} s, "
          f"trace of {len(trace) if trace else 0} steps (shortest: {result.shortest})")
    for run in result.runs:
        print(f"  {run.method:<28} {run.seconds:8.3f} s  {run.outcome:<10} {run.states:,} states")
