"""How an iterating sub-graph node walks its input lists and gathers its outputs.

Its ``v/ti`` takes the lists (all of one length, or the run stops with a
:class:`~petriflow.errors.ContractError`); ``v/next`` hands the inner graph one element
while elements are left, each ``v/gather`` keeps what the inner graph answered, and ``v/to``
sends the gathered lists once the elements are used up.
"""

from __future__ import annotations

from typing import Any

from petriflow.errors import ContractError
from petriflow.runtime._handlers import Iteration
from petriflow.runtime._owed import Owed
from petriflow.runtime._plan import PlanNode
from petriflow.runtime._text import describe

__all__ = ["Iterating"]


class Iterating(Owed):
    """The hooks of iterating sub-graph nodes (see the module)."""

    def _iteration_arm(self, pn: PlanNode) -> None:
        """Let the net go on with the next element while one is left, else with ``to``."""
        it = self._iterations[pn.id]
        more = it.index < it.length
        for t in pn.iter_next:
            if more:
                self._arm(t)
            else:
                self._disarm(t)
        for t in pn.iter_to:
            if more:
                self._disarm(t)
            else:
                self._arm(t)

    def _iteration_start(self, pn: PlanNode, t: int) -> None:
        lists: dict[str, list[Any]] = {}
        for port, place, bottom in pn.iter_ti[t]:
            value = [] if bottom else self._vals[place]
            try:
                # a list subclass of the sender's may fail to be read: no list either
                items = list(value) if isinstance(value, list | tuple) else None
            except Exception:
                items = None
            if items is None:
                self._stop_run(ContractError(f"node {pn.id!r} iterates over input {port!r}, "
                                             f"which received {describe(value)}; an iterating "
                                             f"sub-graph takes lists", node=pn.id, port=port))
                return
            lists[port] = items
        lengths = {len(v) for v in lists.values()}
        if len(lengths) > 1:
            sizes = ", ".join(f"{p}: {len(v)}" for p, v in lists.items())
            self._stop_run(ContractError(f"node {pn.id!r} iterates over lists of different "
                                         f"lengths ({sizes}); its inputs must be lists of one "
                                         f"length", node=pn.id))
            return
        self._iterations[pn.id] = Iteration(lists, lengths.pop() if lengths else 0)
        self._iteration_arm(pn)

    def _iteration_next(self, pn: PlanNode, t: int) -> None:
        it = self._iterations[pn.id]
        for place, port in pn.iter_next[t]:
            self._vals[place] = it.lists[port][it.index]
        it.index += 1
        for u in pn.iter_next:
            self._disarm(u)

    def _iteration_gather(self, pn: PlanNode, t: int) -> None:
        it = self._iterations[pn.id]
        for place, port, bottom in pn.iter_gather[t]:
            if not bottom:  # an element the inner graph answered with ⊥ adds nothing
                it.gathered.setdefault(port, []).append(self._vals[place])
        self._iteration_arm(pn)

    def _iteration_end(self, pn: PlanNode, t: int) -> None:
        it = self._iterations.pop(pn.id)
        for place, port in pn.iter_to[t]:
            self._vals[place] = list(it.gathered.get(port, ()))
        for u in pn.iter_to:
            self._disarm(u)
