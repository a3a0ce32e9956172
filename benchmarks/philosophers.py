"""The dining philosophers as a 1-safe P/T net, for any number of philosophers.

The model is the Model Checking Contest's "Philosophers" (5 places and 5 transitions per
philosopher): philosopher ``i`` thinks, takes fork ``i`` or fork ``i+1`` first (either
order), then the other, eats, and puts both back.  Its reachable state space has ``3**n``
markings, two of which are deadlocks (everyone holding the fork on the same side).

Run ``python benchmarks/philosophers.py N`` to print the net's size and explore it.
"""

from __future__ import annotations

import sys

from petriflow.nets import Net, NetBuilder


def philosophers(n: int) -> Net:
    """The dining philosophers net for ``n >= 2`` philosophers (``5 n`` places)."""
    if n < 2:
        raise ValueError(f"philosophers needs n >= 2 (two forks at least), not {n}")
    b = NetBuilder(f"Philosophers-{n}")
    for i in range(n):
        b.place(f"think_{i}", tokens=1)
        b.place(f"fork_{i}", tokens=1)
        b.place(f"left_{i}")
        b.place(f"right_{i}")
        b.place(f"eat_{i}")
    for i in range(n):
        j = (i + 1) % n
        moves = {
            f"take_left_{i}": ([f"think_{i}", f"fork_{i}"], [f"left_{i}"]),
            f"take_right_{i}": ([f"think_{i}", f"fork_{j}"], [f"right_{i}"]),
            f"then_right_{i}": ([f"left_{i}", f"fork_{j}"], [f"eat_{i}"]),
            f"then_left_{i}": ([f"right_{i}", f"fork_{i}"], [f"eat_{i}"]),
            f"release_{i}": ([f"eat_{i}"], [f"think_{i}", f"fork_{i}", f"fork_{j}"]),
        }
        for name, (takes, gives) in moves.items():
            b.transition(name)
            for p in takes:
                b.arc(p, name)
            for p in gives:
                b.arc(name, p)
    return b.build()


if __name__ == "__main__":
    from petriflow.check import explore

    size = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    net = philosophers(size)
    space = explore(net)
    print(f"{net!r}: {space.states:,} states, {space.edges:,} edges, "
          f"{space.deadlocks} deadlocks, {space.seconds:.2f} s")
