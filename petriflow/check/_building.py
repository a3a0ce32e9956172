"""The reachability graph a marking-by-marking search builds, as the reduced searches do.

:mod:`petriflow.check._reduce` (partial-order reduction) and
:mod:`petriflow.check._confluence` (confluent steps taken eagerly) choose different
successors of a marking; storing them, keeping the budgets and handing back a
:class:`~petriflow.check.ReachabilityGraph` is the same, here.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from petriflow.check._explore import ReachabilityGraph, StateSpace
from petriflow.check._stubborn import _Bits, _Engine

__all__ = ["GraphBuilder"]

#: Bytes of one stored marking's entries besides the marking (dict slot, list slots, ints).
ENTRY_BYTES = 150


def _matrix(engine: _Engine[Any], states: list[Any]) -> np.ndarray:
    """The markings as a ``(states, places)`` array of token counts."""
    n = len(engine.net.places)
    if isinstance(engine, _Bits):
        width = max(1, (n + 7) // 8)
        raw = np.frombuffer(b"".join(s.to_bytes(width, "little") for s in states),
                            dtype=np.uint8).reshape(len(states), width)
        return np.unpackbits(raw, axis=1, bitorder="little")[:, :n].astype(np.int64)
    return np.array(states, dtype=np.int64).reshape(len(states), n)


class GraphBuilder:
    """The states (numbered as found, breadth-first), their depths and the edges of a
    search from ``start``, within ``max_states`` and ``max_memory``."""

    def __init__(self, engine: _Engine[Any], start: Any, max_states: int | None,
                 max_memory: int | None) -> None:
        self.engine = engine
        self.index: dict[Any, int] = {start: 0}
        self.states: list[Any] = [start]
        self.depth: list[int] = [0]
        self.sources: list[int] = []
        self.fired: list[int] = []
        self.targets: list[int] = []
        self.peak = ENTRY_BYTES
        self.max_states = max_states
        self.max_memory = max_memory

    def edge(self, head: int, t: int, successor: Any) -> str | None:
        """Store the firing of ``t`` from state ``head`` to ``successor`` (a new state if
        it is one); the budget that ran out instead, if one did."""
        target = self.index.get(successor)
        if target is None:
            if self.max_states is not None and len(self.states) >= self.max_states:
                return f"max_states={self.max_states} reached"
            target = self.index[successor] = len(self.states)
            self.states.append(successor)
            self.depth.append(self.depth[head] + 1)
            self.peak += self.engine.size(successor) + ENTRY_BYTES
            if self.max_memory is not None and self.peak > self.max_memory:
                return f"max_memory={self.max_memory} bytes reached"
        self.sources.append(head)
        self.fired.append(t)
        self.targets.append(target)
        return None

    def graph(self, reason: str | None, head: int, deadlocks: int, started: float,
              method: str) -> ReachabilityGraph:
        """The graph; after a budget ran out (``reason``), as the explorer gives it: the
        states stored, and only the edges between them out of the states expanded."""
        sources, fired, targets = self.sources, self.fired, self.targets
        if reason is not None:
            stored = len(self.states)
            keep = [i for i, d in enumerate(targets) if d < stored and sources[i] < head]
            sources, fired, targets = ([xs[i] for i in keep] for xs in (sources, fired, targets))
        markings = _matrix(self.engine, self.states)
        top = int(markings.max()) if markings.size else 0
        space = StateSpace(
            states=len(self.states), edges=len(sources), complete=reason is None,
            reason=reason,
            # a reduced graph decides neither safety nor boundedness, except by a
            # counterexample
            safe=False if top > 1 else None, bounded=None, max_tokens=top,
            deadlocks=deadlocks, seconds=time.monotonic() - started,
            peak_bytes=self.peak + markings.nbytes, levels=max(self.depth) + 1,
            method=method)
        return ReachabilityGraph(self.engine.net,
                                 markings.astype(np.uint8 if top < 256 else np.int64),
                                 np.asarray(sources, dtype=np.int64),
                                 np.asarray(fired, dtype=np.int64),
                                 np.asarray(targets, dtype=np.int64),
                                 np.asarray(self.depth, dtype=np.int64), space)
