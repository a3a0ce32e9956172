"""Weighted nets with unsafe places, in the style of the MCC's SatelliteMemory model.

Not a benchmark: the generator ``bench_weighted.py`` times.  ``memory(cells, users)`` is a
pool of ``cells`` memory cells shared by ``users`` processes.  Process ``i`` asks
(``ask``), is granted ``w_i = 1 + i % 3`` cells at once (``grant``: an arc of weight
``w_i``), takes ``w_i`` more while it works (``grow``, reading its ``busy`` place), frees
them one at a time (``free``), goes idle (``done``) and hands back what it still holds
(``back``).  The pool and the per-process ``held`` places hold many tokens, so the net is
neither ordinary nor safe; every transition moves as many tokens as it takes, so the
all-ones vector is a place invariant covering every place (structurally bounded).  It has
``C(cells + users, users) * 3**users`` markings at most (fewer where the weights leave
cells stranded).  ``leaky=True`` adds a transition that mints a cell, which makes it
unbounded; ``guarded=True`` adds one that would mint a cell but needs a token on a place
that never gets one: the net stays bounded, but no place invariant proves it, so the
explorer must run its covering test throughout.

    python benchmarks/satellite.py 30 3     # explore one size
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from petriflow.nets import Net, NetBuilder


def memory(cells: int, users: int, *, leaky: bool = False, guarded: bool = False) -> Net:
    """The shared-memory net with ``cells`` cells and ``users`` processes."""
    suffix = ("-leaky" if leaky else "") + ("-guarded" if guarded else "")
    b = NetBuilder(f"memory-{cells}-{users}{suffix}")
    b.place("pool", tokens=cells)
    if guarded:
        b.place("never")
        b.transition("mint")
        b.read_arc("never", "mint")
        b.arc("mint", "pool")
    for i in range(users):
        w = 1 + i % 3
        idle, wait, busy, held = (b.place(f"{s}{i}", tokens=int(s == "idle"))
                                  for s in ("idle", "wait", "busy", "held"))
        for name, pre, post, read in (
            (f"ask{i}", {idle: 1}, {wait: 1}, {}),
            (f"grant{i}", {wait: 1, "pool": w}, {busy: 1, held: w}, {}),
            (f"grow{i}", {"pool": w}, {held: w}, {busy: 1}),
            (f"free{i}", {held: 1}, {"pool": 1}, {busy: 1}),
            (f"done{i}", {busy: 1}, {idle: 1}, {}),
            (f"back{i}", {held: 1}, {"pool": 1}, {idle: 1}),
        ):
            b.transition(name)
            for place, weight in pre.items():
                b.arc(place, name, weight)
            for place, weight in post.items():
                b.arc(name, place, weight)
            for place, weight in read.items():
                b.read_arc(place, name, weight)
        if leaky and i == 0:
            b.transition("leak")
            b.read_arc(busy, "leak")
            b.arc("leak", "pool")
    return b.build()


if __name__ == "__main__":
    from petriflow.check import explore

    space = explore(memory(int(sys.argv[1]), int(sys.argv[2])), progress=True)
    print(f"{space.states:,} states, {space.edges:,} edges, {space.seconds:.2f} s, "
          f"{space.states_per_second:,.0f} states/s, max {space.max_tokens} tokens")
