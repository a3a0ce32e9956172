"""How a compiled net becomes what a run fires from: live nodes, tables and hooks.

:meth:`Setup._install` runs when the runtime is made and again after a graph change: it
makes (or, after a change, keeps) each node's :class:`~petriflow.runtime._handlers.Live`
state and object, checks rates and deadlines, builds the firing tables and gives each
transition that needs node code, a clock or bookkeeping its hook.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from functools import partial
from typing import Any

from petriflow.errors import NodeError, PetriflowError, RunError
from petriflow.nets import Net
from petriflow.runtime._handlers import DEADLINE_FLOOR, DEADLINE_PERIODS, Context, Live
from petriflow.runtime._observe import Observing
from petriflow.runtime._plan import CTRL, PlanNode, make_plan
from petriflow.runtime._text import describe, describe_error

__all__ = ["Setup"]


class Setup(Observing):
    """Installing a net (see the module)."""

    def _install(self, net: Net, marking: list[int] | None, vals: list[Any] | None,
                 carried: Mapping[str, Live]) -> None:
        rates, groups = self._rates, self._groups
        plan = make_plan(self.graph, net)
        self.net = net
        self._plan = plan
        self._live = {}
        group_of = {k: g for g, ks in groups.items() for k in ks}
        unknown = [k for k in (*group_of, *rates, *self._deadlines) if k not in plan.nodes]
        if unknown and not carried:  # after a change, settings of removed nodes lapse
            raise RunError(f"graph {self.graph.name!r} has no node {unknown[0]!r}; its nodes "
                           f"are: {', '.join(k for k in plan.nodes if not k.startswith('*'))}",
                           node=unknown[0])
        for k, pn in plan.nodes.items():
            if pn.kind not in ("node", "env"):
                continue
            old = carried.get(k)
            if old is not None and old.plan.type is pn.type and old.plan.kind == pn.kind:
                # the same node: keep its object, its profile and its unfinished handler
                live = old
                live.plan, live.args, live.rate = pn, {}, None
                if live.armed_item is not None:
                    live.pending.appendleft(live.armed_item)
                live.armed, live.armed_item = -1, None
            else:
                live = Live(pn, group=group_of.get(k, k))
                releases = getattr(pn.type, "releases_gil", None)
                if k in group_of or releases is not None:
                    # a group's nodes share their thread by request; a type that says
                    # whether its code releases the GIL needs no measuring
                    live.inline, live.declared = not (k in group_of or releases), True
            if pn.kind == "node" and pn.type is not None:
                if live.obj is None:
                    live.obj = self._instantiate(pn)
                rate = rates.get(k, getattr(pn.type, "rate", None))
                if rate is not None:
                    if not (isinstance(rate, int | float) and rate > 0 and math.isfinite(rate)):
                        raise RunError(f"node {k!r}: rate {rate!r} is not a positive number "
                                       f"of Hz", node=k)
                    if any(plan.nodes[k].ti_inputs.get(t) for t in pn.starts):
                        raise RunError(f"node {k!r} has connected inputs; only sources run at "
                                       f"a rate", node=k)
                    live.rate = float(rate)
                deadline = self._deadlines.get(k, getattr(pn.type, "deadline", None))
                if deadline is not None:
                    if not (isinstance(deadline, int | float) and deadline > 0
                            and math.isfinite(deadline)):
                        raise RunError(f"node {k!r}: deadline {deadline!r} is not a positive "
                                       f"number of seconds", node=k)
                    live.deadline = float(deadline)
                elif live.rate is not None:
                    live.deadline = max(DEADLINE_PERIODS / live.rate, DEADLINE_FLOOR)
            self._live[k] = live
            self._prepare(live, net)
        #: the handlers' deadlines, which a run's watchdog watches
        self._limits = [live.deadline for live in self._live.values() if live.deadline is not None]
        n_t, n_p = len(net.transitions), len(net.places)
        self._marks = list(net.initial if marking is None else marking)
        self._vals = [None] * (n_p + 1) if vals is None else vals
        self._pre = [tuple(p for p, _ in net.pre[t]) for t in range(n_t)]
        self._post = [tuple(p for p, _ in net.post[t]) for t in range(n_t)]
        self._needers = [tuple(sorted(set(net.consumers[p]) | set(net.readers[p])))
                         for p in range(n_p)]
        self._moves = plan.moves
        places = net.places
        #: per transition, the busy places it consumes or reads (a run's own variant)
        self._busy = [tuple(p for p, _ in (*net.pre[t], *net.read[t])
                            if places[p].role == "busy") for t in range(n_t)]
        self._hooks = [None] * n_t
        #: the transitions after which a run looks at the clock: those that start a handler
        self._code = [False] * n_t
        self._armed = [k != CTRL for k in plan.kinds]
        for k, live in self._live.items():
            pn = live.plan
            for t in pn.starts:
                self._hooks[t] = partial(self._start, live)
                self._code[t] = True
                if live.rate is not None:
                    self._armed[t] = False
            for t in (*pn.to_places, *pn.slot_done.values()):
                self._hooks[t] = partial(self._finish_step, live)
            for t in pn.event_places:
                self._hooks[t] = partial(self._event_fired, live)
            for t in pn.group_none.values():
                self._hooks[t] = partial(self._none_fired, live)
            if live.rate is not None:
                self._schedule(k, self.clock.now())
        for pn in plan.nodes.values():
            if pn.iterate:
                for t in pn.iter_ti:
                    self._hooks[t] = partial(self._iteration_start, pn)
                for t in pn.iter_next:
                    self._hooks[t] = partial(self._iteration_next, pn)
                for t in pn.iter_gather:
                    self._hooks[t] = partial(self._iteration_gather, pn)
                for t in pn.iter_to:
                    self._hooks[t] = partial(self._iteration_end, pn)
                if pn.id in self._iterations:
                    self._iteration_arm(pn)
        for conn, taps in self._taps.items():
            for t, _ in plan.conn_inputs.get(conn, ()):
                self._hooks[t] = partial(self._tapped, taps)
        self._fuse_steps()
        #: the rest of a fused step that was fired one by one (they fire before anything
        #: else, so that both ways of firing make the same choices)
        self._forced = deque()
        self._missing = [0] * n_t
        self._pos = [-1] * n_t
        self._sched = []
        for t in range(n_t):
            self._missing[t] = sum(1 for p in set(self._pre[t]) | {p for p, _ in net.read[t]}
                                   if not self._marks[p])
            if not self._missing[t] and self._armed[t]:
                self._add(t)
        start = None if marking is None else net.describe_marking(marking)
        reason = "start" if not self._nets else "change"
        self._begin_segment(start, reason)
        for live in self._live.values():
            if live.disabled:
                for t in live.plan.starts:
                    self._disarm(t)
            elif live.pending:
                self._advance(live)

    def _prepare(self, live: Live, net: Net) -> None:
        """Precompute where a node's arguments come from and what its outputs are."""
        pn, spec = live.plan, live.plan.spec
        none_slot = len(net.places)
        params = {f"in_{p.name}": p.name for p in spec.params} if spec else {}
        for t, inputs in pn.ti_inputs.items():
            where = {port: none_slot if bottom else p for port, p, bottom in inputs}
            names = [i.name for i in spec.inputs if i.name not in params] if spec else \
                list(where)
            # the handler holds its messages: the input places, whose tokens ti consumed,
            # let go of them (see ``_plan.cleared``)
            marked = {p for p, _ in net.post[t]}
            live.args[t] = (tuple(where.get(n, none_slot) for n in names),
                            tuple((where[port], name) for port, name in params.items()
                                  if where.get(port, none_slot) != none_slot),
                            tuple(sorted(({p for p, _ in net.pre[t]} - marked)
                                         & {p for _, p, _ in inputs})))
        if spec is not None:
            outs = {f"out_{p.name}": p.name for p in spec.params}
            live.data_outputs = tuple(o for o in spec.outputs if o.name not in outs)
            live.param_outputs = tuple(outs.items())

    def _instantiate(self, pn: PlanNode) -> Any:
        cls = pn.type
        if cls is None:
            raise AssertionError(f"node {pn.id!r} has no type")
        try:
            obj: Any = cls(**pn.params)
        except PetriflowError:
            raise
        except Exception as error:
            raise NodeError(f"node {pn.id!r}: creating {cls.__name__}(**{describe(pn.params)}) "
                            f"raised {describe_error(error)}", node=pn.id) from error
        if not isinstance(getattr(obj, "params", None), dict):
            obj.params = {p.name: p.default for p in cls.spec.params} | pn.params
        obj._petriflow_context = Context(self, pn.id)
        return obj
