"""The reference runtime: plays the token game of a compiled graph and calls node code.

The runtime compiles the graph at the colour level (``⊥`` and activity unfolded, SEMANTICS.md
section 6) and fires only what that net enables.  Node code runs exactly where the net says:
``process`` between ``k/ti`` and ``k/to``, a slot handler between ``k.s/fire[c]`` and
``k.s/done[c]``; an event a handler triggers fires ``k.e/fire[h]`` once the net enables it,
before the handler's ``to``/``done``.  Which ``to`` variant fires is the node's choice of
messages (``B`` or ``⊥`` per output), checked against its declared contract; an exclusive
group the run triggered no member of closes by its ``k.g/none[h]`` before the end.  An
iterating sub-graph node runs ``v/next`` while its input lists have elements left and
``v/to`` (sending the gathered messages as a list) once they are used up.

The hot path keeps, per transition, the count of input places (consumed or read) that lack
a token and an index list of the transitions that are enabled *and* armed (a transition that
waits for node code, a clock or the environment is armed when that happened), updated from
the places each firing touched; markings are one mutable list, never copied per step.  The
bookkeeping that always follows a transition (``_plan.fused_steps``) fires with it as one
step.  Beside this module: ``_plan`` (the static tables of a net), ``_handlers`` (who runs a
handler: jobs, live nodes, threads), ``_contract`` (what a node promised), ``_change``
(carrying a marking over a live change).
"""

from __future__ import annotations

import contextlib
import heapq
import math
import os
import random
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping
from functools import partial
from typing import Any, Literal

from petriflow.compile import compile_graph
from petriflow.errors import ContractError, GraphError, NodeError, PetriflowError, RunError
from petriflow.graph import Graph
from petriflow.nets import Marking, Net
from petriflow.runtime._change import carry
from petriflow.runtime._clock import Clock, RealClock
from petriflow.runtime._contract import check_trigger, closing, gate_closed, outputs
from petriflow.runtime._handlers import (
    DEADLINE_FLOOR,
    DEADLINE_PERIODS,
    INLINE_BELOW,
    MEASURED_RUNS,
    SETTLE_GRACE,
    Context,
    Iteration,
    Job,
    Live,
    Watchdog,
    Worker,
)
from petriflow.runtime._plan import (
    BOTTOM,
    CTRL,
    FREE,
    Fused,
    PlanNode,
    fused_steps,
    make_plan,
)
from petriflow.runtime._record import Record, Segment
from petriflow.runtime._report import (
    ConnectionState,
    HandlerTally,
    Incident,
    NodeProfile,
    NodeState,
    RunReport,
    Snapshot,
    Tap,
    TapMessage,
)
from petriflow.runtime._stream import RecordFile, RecordWriter
from petriflow.runtime._text import describe, describe_error

__all__ = ["Runtime"]

Scheduler = Literal["sequential", "threaded"]
Policy = Literal["stop", "disable"]

class Runtime:
    """Run a graph: the token game of its colour-level net, with node code in between.

    Parameters
    ----------
    graph
        A valid graph; it is compiled with ``compile_graph(graph, colours=True)``.
    scheduler
        ``"sequential"``: everything on the calling thread, the choice among enabled
        transitions made by a ``random.Random(seed)``, so a run is reproducible.
        ``"threaded"``: node code runs on worker threads, one per thread group, while the
        token game stays on the calling thread; nodes of one group share a thread.  A
        short handler is not worth a thread: a node whose first ``MEASURED_RUNS`` (3) runs
        took less than ``INLINE_BELOW`` (0.2 ms) at the least runs on the calling thread
        until a run takes longer.  A node type may declare it instead: a class attribute
        ``releases_gil = True`` (its code waits on hardware or releases the GIL: always a
        thread) or ``False`` (always the calling thread); nodes in ``groups`` always run
        on their group's thread.
        A run ends at its ``duration`` whatever the handlers do: the sequential scheduler
        looks at the clock after every handler, the threaded one stops handing out work
        and waits at most ``SETTLE_GRACE`` (0.1) seconds for the handlers under way.  A
        handler cannot be killed: one still running then goes on on its thread, the
        :class:`RunReport` names its node (``running``), and its result is taken in by the
        next :meth:`run`.
    seed
        The seed of the choice policy.
    clock
        The clock rated sources run by (default :class:`RealClock`).
    rates
        ``{node id: Hz}``: sources that run at a rate (a node type may also declare a
        class attribute ``rate``); other sources run as fast as they are notified.
    groups
        ``{group: node ids}`` (threaded); a node in no group gets a thread of its own.
    on_error
        What a failing node does to the run.  A node fails when its code raises (anything,
        ``SystemExit`` included; an exception that cannot be printed is described by its
        type) or breaks its contract: a return value of the wrong shape or for an output it
        does not have, a message of the wrong type, no message on an ``always`` output or one
        on a ``never`` output, an event it has not or that this handler may not trigger, an
        ``always`` event missed or triggered twice, two events of one exclusive group.  A
        breach counts even when the node's code catches the ``ContractError`` it raised.
        Every failure is an :class:`Incident` (:attr:`incidents`, and a line of the
        record).  ``"stop"`` ends the run: :meth:`run` raises the
        :class:`~petriflow.errors.NodeError` or :class:`~petriflow.errors.ContractError`.
        ``"disable"`` disables the node (it keeps its tokens and never runs again) and the
        run goes on.  A ``KeyboardInterrupt`` in node code stops the run under either
        policy, and is raised on.
    record
        Whether to record the firing sequence (:attr:`record`): ``True`` keeps it in
        memory, a path streams it to that file as the run goes (``petriflow-record/2``,
        memory bounded whatever the length of the run; see
        :class:`~petriflow.runtime.RecordWriter`), closed by :meth:`close`.
    fused
        Fire the bookkeeping that always follows a transition together with it, as one
        step (default): the transitions that take the only token of a place nothing else
        consumes or reads, that have no other input and wait for no node code (a
        connection's ``o``, ``no`` and ``ni``, a node's ``ni``; see
        :func:`~petriflow.runtime._plan.fused_steps`).  ``fused=False`` fires them one by
        one through the general enabled-list machinery; the choices and so the record are
        the same either way (the record always holds every firing of the net).

    deadlines
        ``{node id: seconds}``: how long one run of a node's handler may take (a node type
        may also declare a class attribute ``deadline``); a rated node's default is
        ``DEADLINE_PERIODS`` (10) periods of its rate, at least ``DEADLINE_FLOOR`` (1) s.
        A handler still running past it is reported while it runs: an
        :class:`Incident` of kind ``"overrun"`` (action ``"reported"``) appears in
        :attr:`incidents` at once, from a watchdog thread.  The handler is not stopped
        (Python cannot); the threaded scheduler still ends its run at its ``duration`` and
        names the node in the report's ``running``.

    Examples
    --------
    >>> from petriflow.graph import Graph, node
    >>> @node
    ... def count() -> int:
    ...     return 1
    >>> @node
    ... def show(n: int) -> None: ...
    >>> g = Graph("demo")
    >>> c, s = g.add(count, "count"), g.add(show, "show")
    >>> _ = g.connect(c.out, s.n)
    >>> rt = Runtime(g, seed=1)
    >>> rt.run(steps=100).reason
    'steps'
    >>> rt.profile()["show"].count > 5
    True
    """

    def __init__(self, graph: Graph, *, scheduler: Scheduler = "sequential", seed: int = 0,
                 clock: Clock | None = None, rates: Mapping[str, float] | None = None,
                 groups: Mapping[str, Iterable[str]] | None = None, on_error: Policy = "stop",
                 record: bool | str | os.PathLike[str] = True, fused: bool = True,
                 deadlines: Mapping[str, float] | None = None) -> None:
        if scheduler not in ("sequential", "threaded"):
            raise RunError(f"scheduler {scheduler!r} is unknown; use 'sequential' or "
                           f"'threaded'")
        if on_error not in ("stop", "disable"):
            raise RunError(f"on_error={on_error!r} is no policy; use 'stop' or 'disable'")
        if not isinstance(graph, Graph):
            raise RunError(f"Runtime needs a Graph, got {type(graph).__name__}")
        self.graph = graph
        self.scheduler = scheduler
        self._threaded = scheduler == "threaded"
        self.seed = seed
        self.clock: Clock = clock if clock is not None else RealClock()
        self.on_error: Policy = on_error
        self.recording = record is not False
        #: where the record streams to (``None``: it is kept in memory)
        self._sink: RecordWriter | None = None
        self.fused = fused
        self._rng = random.Random(seed)
        self._param_lock = threading.Lock()
        self._stop = False
        self._interrupted = False
        #: the token-game thread is in node code or waiting, not inside a firing: a second
        #: Ctrl-C may raise there without breaking the marking or the record
        self._safe = False
        self._error: PetriflowError | None = None
        self._incidents: list[Incident] = []
        self._segments: list[Segment] = []
        self._taps: dict[str, list[Tap]] = {}
        self._timers: list[tuple[float, int, str]] = []
        self._timer_seq = 0
        self._workers: dict[str, Worker] = {}
        self._done: deque[Job] = deque()
        self._inbox: deque[tuple[str, str, Any]] = deque()
        self._wake = threading.Condition()
        self._inflight = 0
        self._running = False
        self._steps = 0
        self._received: dict[str, list[Any]] = {}
        self._iterations: dict[str, Iteration] = {}
        self._rates = dict(rates or {})
        self._deadlines = dict(deadlines or {})
        self._groups = {g: tuple(ks) for g, ks in (groups or {}).items()}
        self._nets: list[Net] = []
        net = compile_graph(graph, colours=True)
        if not isinstance(record, bool):
            self._sink = RecordWriter(record)
        try:
            self._install(net, None, None, {})
        except BaseException:
            if self._sink is not None:  # no run, no record
                self._sink.discard()
            raise

    # -- set-up ------------------------------------------------------------------------

    def _install(self, net: Net, marking: list[int] | None, vals: list[Any] | None,
                 carried: Mapping[str, Live]) -> None:
        rates, groups = self._rates, self._groups
        plan = make_plan(self.graph, net)
        self.net = net
        self._plan = plan
        self._live: dict[str, Live] = {}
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
            self._prepare(live, len(net.places))
        n_t, n_p = len(net.transitions), len(net.places)
        self._marks = list(net.initial if marking is None else marking)
        self._vals: list[Any] = [None] * (n_p + 1) if vals is None else vals
        self._pre = [tuple(p for p, _ in net.pre[t]) for t in range(n_t)]
        self._post = [tuple(p for p, _ in net.post[t]) for t in range(n_t)]
        self._needers = [tuple(sorted(set(net.consumers[p]) | set(net.readers[p])))
                         for p in range(n_p)]
        self._moves = plan.moves
        places = net.places
        #: per transition, the busy places it consumes or reads (a run's own variant)
        self._busy = [tuple(p for p, _ in (*net.pre[t], *net.read[t])
                            if places[p].role == "busy") for t in range(n_t)]
        self._hooks: list[Callable[[int], None] | None] = [None] * n_t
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
        self._forced: deque[int] = deque()
        self._missing = [0] * n_t
        self._pos = [-1] * n_t
        self._sched: list[int] = []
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

    def _fuse_steps(self) -> None:
        """Work out the fused steps (again after a hook was added: a tap)."""
        hooks, kinds = self._hooks, self._plan.kinds
        free = [k == FREE and h is None for k, h in zip(kinds, hooks, strict=True)]
        self._steps_of: list[Fused | None] = fused_steps(
            self.net, free, [h is None for h in hooks], self._moves)

    def _prepare(self, live: Live, none_slot: int) -> None:
        """Precompute where a node's arguments come from and what its outputs are."""
        pn, spec = live.plan, live.plan.spec
        params = {f"in_{p.name}": p.name for p in spec.params} if spec else {}
        for t, inputs in pn.ti_inputs.items():
            where = {port: none_slot if bottom else p for port, p, bottom in inputs}
            names = [i.name for i in spec.inputs if i.name not in params] if spec else \
                list(where)
            live.args[t] = (tuple(where.get(n, none_slot) for n in names),
                            tuple((where[port], name) for port, name in params.items()
                                  if where.get(port, none_slot) != none_slot))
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

    def _begin_segment(self, start: Mapping[str, int] | None, reason: str) -> None:
        self._firings: list[int] | RecordWriter = []
        if self._sink is not None:
            self._sink.begin(self.net, start, reason)
            self._firings = self._sink
        self._segment_start = start
        self._segment_reason = reason
        self._segment_net = self.net

    # -- the enabled list --------------------------------------------------------------

    def _add(self, t: int) -> None:
        self._pos[t] = len(self._sched)
        self._sched.append(t)

    def _remove(self, t: int) -> None:
        i = self._pos[t]
        last = self._sched.pop()
        if last != t:
            self._sched[i] = last
            self._pos[last] = i
        self._pos[t] = -1

    def _arm(self, t: int) -> None:
        self._armed[t] = True
        if not self._missing[t] and self._pos[t] < 0:
            self._add(t)

    def _disarm(self, t: int) -> None:
        self._armed[t] = False
        if self._pos[t] >= 0:
            self._remove(t)

    def _set_tokens(self, p: int, count: int) -> None:
        """Change a place outside the token game (a reset), keeping the tables right."""
        before, self._marks[p] = self._marks[p], count
        if bool(before) == bool(count):
            return
        for u in self._needers[p]:
            self._missing[u] += -1 if count else 1
            if self._missing[u] == 0 and self._armed[u] and self._pos[u] < 0:
                self._add(u)
            elif self._missing[u] and self._pos[u] >= 0:
                self._remove(u)

    # -- running -----------------------------------------------------------------------

    def run(self, steps: int | None = None, duration: float | None = None) -> RunReport:
        """Fire transitions until ``steps`` firings, ``duration`` seconds of the clock,
        :meth:`stop`, a stopping failure, or a marking where nothing can happen any more.

        With the threaded scheduler it returns once the handlers still running have
        finished, so that between runs no node code runs; after its ``duration`` or a
        Ctrl-C it waits for them at most ``SETTLE_GRACE`` (0.1) seconds and names the nodes
        it left running in the report's ``running``.  Raises the
        :class:`~petriflow.errors.NodeError` or :class:`~petriflow.errors.ContractError` of
        a failing node under ``on_error="stop"`` (after recording it as an incident; the
        record replays up to the failure), and ``RunError`` on every later call.
        """
        if steps is not None and (not isinstance(steps, int) or steps < 0):
            raise RunError(f"steps={steps!r}: give a count >= 0")
        if duration is not None and not duration >= 0:
            raise RunError(f"duration={duration!r}: give seconds >= 0")
        if self._error is not None:
            raise RunError(f"the run of {self.graph.name!r} stopped after an error: "
                           f"{self._error}")
        if self._running:
            raise RunError(f"the graph {self.graph.name!r} is running already")
        self._running, self._stop, self._interrupted = True, False, False
        if self.scheduler == "threaded":
            self._start_workers()
        clock = self.clock
        began, wall = clock.now(), time.perf_counter()
        until = None if duration is None else began + duration
        limit = -1 if steps is None else steps
        base = self._steps
        limits = [live.deadline for live in self._live.values() if live.deadline is not None]
        watchdog = None
        if limits:
            watchdog = Watchdog(self, min(0.25, max(0.005, min(limits) / 4)))
            watchdog.start()
        try:
            with self._graceful_interrupt():
                fired, reason = self._loop(limit, until)
                self._steps = base + fired
                bounded = reason == "duration" or self._interrupted
                self._settle(time.perf_counter() + SETTLE_GRACE if bounded else None)
        finally:
            self._running = False
            if watchdog is not None:
                watchdog.halt.set()
                watchdog.join()
        if self._interrupted:
            self._interrupted = False
            raise KeyboardInterrupt
        if self._error is not None:
            raise self._error
        running = tuple(k for k, live in self._live.items()
                        if live.job is not None and live.job.running)
        return RunReport(fired, reason, clock.now() - began, time.perf_counter() - wall,
                         running)

    @contextlib.contextmanager
    def _graceful_interrupt(self) -> Iterator[None]:
        """Let a Ctrl-C end the run between two firings, not inside one.

        An interrupt landing in the middle of a firing would leave a marking and a record
        that disagree (the record would not replay).  While a run goes on in the main
        thread, the first SIGINT asks the run to stop after the firing and handler under
        way and :meth:`run` then raises ``KeyboardInterrupt``; a second one raises at once
        in node code or a wait (for a handler that does not return), and is a no-op inside
        the token game, which returns at the next firing anyway.  A program's own SIGINT
        handler is left alone.
        """
        if threading.current_thread() is not threading.main_thread() or \
                signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
            yield
            return

        def interrupt(signum: int, frame: object) -> None:
            if self._interrupted and self._safe:
                raise KeyboardInterrupt
            self._interrupted = self._stop = True

        signal.signal(signal.SIGINT, interrupt)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, signal.default_int_handler)

    def _loop(self, limit: int, until: float | None,
              ) -> tuple[int, Literal["steps", "duration", "dead", "stopped", "error"]]:
        marks, missing, armed, pos, sched = (self._marks, self._missing, self._armed,
                                             self._pos, self._sched)
        pre, post, needers, moves, hooks, vals = (self._pre, self._post, self._needers,
                                                  self._moves, self._hooks, self._vals)
        fused_of, forced = self._steps_of, self._forced
        fusing = self.fused
        rnd = self._rng.random
        record = self._firings.append if self.recording else None
        record_all = self._firings.extend if self.recording else None
        done, inbox, timers, clock = self._done, self._inbox, self._timers, self.clock
        code = self._code
        fired, base = 0, self._steps
        expired = until is not None and clock.now() >= until
        while True:
            if forced:
                # the rest of a step fired one by one comes first, whatever else happens
                if fired == limit:
                    return fired, "steps"
                t = forced.popleft()
                armed[t] = True  # disarmed while it waited here: see below
                step = None
            else:
                if expired:
                    return fired, "duration"
                if self._stop:
                    return fired, "error" if self._error is not None else "stopped"
                if fired == limit:
                    return fired, "steps"
                if done or inbox:
                    self._steps = base + fired
                    self._drain()
                    continue
                if timers and timers[0][0] <= clock.now():
                    self._due()
                n = len(sched)
                if not n:
                    reason = self._idle(until)
                    if reason is not None:
                        return fired, reason
                    continue
                t = sched[int(rnd() * n)] if n > 1 else sched[0]
                step = fused_of[t]
                if step is not None and not (fusing and (limit < 0 or
                                                         fired + step.size <= limit)):
                    # the members fire next, by the loop above; disarmed meanwhile, they
                    # stay out of the enabled list as in a fused step, which keeps the
                    # list's order and so the choices the same
                    for u in step.seq[1:]:
                        armed[u] = False
                        forced.append(u)
                    step = None
            for p in pre[t]:
                c = marks[p] - 1
                marks[p] = c
                if not c:
                    for u in needers[p]:
                        missing[u] += 1
                        if pos[u] >= 0:
                            i = pos[u]
                            last = sched.pop()
                            if last != u:
                                sched[i] = last
                                pos[last] = i
                            pos[u] = -1
            if step is None:
                for s, d in moves[t]:
                    vals[d] = vals[s]
                produced = post[t]
            else:
                for p in step.inner:
                    if marks[p]:
                        self._steps = base + fired
                        raise self._unsafe(p, marks[p] + 1, t)
                for s, d in step.moves:
                    vals[d] = vals[s]
                produced = step.post
            for p in produced:
                c = marks[p] + 1
                marks[p] = c
                if c == 1:
                    for u in needers[p]:
                        m = missing[u] - 1
                        missing[u] = m
                        if not m and armed[u]:
                            pos[u] = len(sched)
                            sched.append(u)
                else:
                    self._steps = base + fired
                    raise self._unsafe(p, c, t)
            if step is not None:
                if record_all is not None:
                    record_all(step.seq)
                fired += step.size
                continue  # a fused step runs no hook: its members have none
            if record is not None:
                record(t)
            fired += 1
            hook = hooks[t]
            if hook is not None:
                self._steps = base + fired  # what hooks report as the step
                hook(t)
                # only a handler takes time that matters: the clock is read after each one
                # (the sequential scheduler ran it, the threaded one handed it out), never
                # after the bookkeeping firings in between; what is due at the very end
                # still runs (a simulated clock stands still there until all of it has)
                if code[t] and until is not None and clock.now() > until:
                    expired = True

    def _unsafe(self, p: int, count: int, t: int) -> RunError:
        return RunError(f"place {self.net.places[p].name!r} holds {count} tokens "
                        f"after {self.net.transitions[t].name!r}: the graph's net is not "
                        f"1-safe (run 'petriflow check' on it)")

    def _idle(self, until: float | None,
              ) -> Literal["duration", "dead", "stopped"] | None:
        """Nothing is enabled: wait for node code, a timer or the environment."""
        clock = self.clock
        now = clock.now()
        if until is not None and now >= until:
            return "duration"
        if self._inflight:
            with self._wake:
                if not (self._done or self._inbox or self._stop):
                    wait = 0.05 if not self._timers else max(0.0, self._timers[0][0] - now)
                    if until is not None:
                        wait = min(wait, max(0.0, until - now))
                    self._safe = True
                    try:
                        self._wake.wait(min(wait, 0.05))
                    finally:
                        self._safe = False
            return None
        if self._timers:
            due = self._timers[0][0]
            self._safe = True
            try:
                if until is not None and due > until:
                    clock.sleep_until(until)
                    return "duration"
                clock.sleep_until(due)
            finally:
                self._safe = False
            return None
        if self._inbox:
            return None
        return "dead"

    def _overdue(self) -> None:
        """Report each handler running past its node's deadline, once (watchdog thread)."""
        now = time.perf_counter()
        for k, live in list(self._live.items()):
            job, deadline = live.job, live.deadline
            if job is None or deadline is None or not job.running or job.overrun:
                continue
            took = now - job.began
            if took > deadline:
                job.overrun = True
                where = "process" if job.handler == "process" else f"slot {job.handler!r}"
                self._incidents.append(Incident(
                    self._steps, k, None, "overrun",
                    f"node {k!r} has run {where} for {took:.3g} s, past its deadline of "
                    f"{deadline:.3g} s; it is still running", "reported"))

    def _due(self) -> None:
        now = self.clock.now()
        while self._timers and self._timers[0][0] <= now:
            _, _, k = heapq.heappop(self._timers)
            live = self._live[k]
            if not live.disabled:
                for t in live.plan.starts:
                    self._arm(t)

    def _schedule(self, k: str, when: float) -> None:
        self._timer_seq += 1
        heapq.heappush(self._timers, (when, self._timer_seq, k))

    def stop(self) -> None:
        """Ask a running :meth:`run` to return (thread-safe; it returns ``"stopped"``)."""
        with self._wake:
            self._stop = True
            self._wake.notify_all()

    def close(self) -> None:
        """Stop the worker threads of the threaded scheduler (a later run starts them).

        A thread whose handler a run left running (see :meth:`run`) is not waited
        for: it ends once that handler returns, and what the handler produced is dropped.
        """
        for worker in self._workers.values():
            worker.submit(None)
        for worker in self._workers.values():
            if not worker.busy:
                worker.join()
        self._workers.clear()
        if self._sink is not None:
            self._sink.close(self._segment_net.describe_marking(self._marks),
                             [str(i) for i in self._incidents])

    def __enter__(self) -> Runtime:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _start_workers(self) -> None:
        for live in self._live.values():
            if live.obj is not None and live.group not in self._workers:
                worker = Worker(live.group, self)
                self._workers[live.group] = worker
                worker.start()

    # -- node code ---------------------------------------------------------------------

    def _start(self, live: Live, t: int) -> None:
        """A ``ti`` or slot ``fire`` fired: hand the handler its inputs."""
        pn = live.plan
        if live.rate is not None:
            for u in pn.starts:
                self._disarm(u)
            self._schedule(pn.id, self.clock.now() + 1.0 / live.rate)
        if t in pn.slot_fires:
            slot, key, place = pn.slot_fires[t]
            job = Job(live, slot, key, (self._vals[place],))
        else:
            job = Job(live, "process", "process", self._inputs(live, t))
        live.job = job
        if live.obj is None:
            self._environment(live, job)
            self._complete(job)
        elif self._threaded and not live.inline:
            self._inflight += 1
            self._workers[live.group].submit(job)
        else:
            self._safe = True
            self._execute(job)
            self._safe = False
            if live.inline and not live.declared and job.duration >= INLINE_BELOW:
                live.inline = None  # it ran long: back to its thread, measured anew
                live.measured = 0
            self._complete(job)

    def _inputs(self, live: Live, t: int) -> tuple[Any, ...]:
        vals = self._vals
        places, params = live.args[t]
        for p, name in params:
            if vals[p] is not None:
                self._set_param(live, name, vals[p])
        return tuple([vals[p] for p in places])

    def _environment(self, live: Live, job: Job) -> None:
        """The handlers of top-level graph ports: data in, data out, events out."""
        pn = live.plan
        port = pn.port
        if port is None:
            raise AssertionError(f"environment node {pn.id!r} without its graph port")
        if port.kind == "*O":
            job.result = live.queue.popleft()
            if live.queue:
                for u in pn.starts:
                    self._arm(u)
            else:
                for u in pn.starts:
                    self._disarm(u)
        else:
            self._received.setdefault(port.name, []).append(job.args[0] if job.args else None)

    def _execute(self, job: Job) -> None:
        """Run one handler (on whatever thread the scheduler chose)."""
        live = job.node
        obj = live.obj
        began = time.perf_counter()
        job.began, job.running = began, True
        try:
            if job.handler == "process":
                job.result = obj.process(*job.args)
            else:
                decl = live.plan.spec.port(job.handler) if live.plan.spec else None
                name = getattr(decl, "handler", None) or job.handler
                job.result = getattr(obj, name)(*job.args)
        except BaseException as error:  # node code may raise anything; reported, not lost
            job.error = error
        job.running = False
        job.duration = time.perf_counter() - began

    def _finished(self, job: Job) -> None:
        """A worker finished ``job``: hand it to the token-game thread."""
        with self._wake:
            self._done.append(job)
            self._wake.notify_all()

    def _settle(self, deadline: float | None) -> None:
        """Wait for the handlers still running on workers and take in their results
        (without firing), so that between runs no node code runs; with a ``deadline``
        (``time.perf_counter``), no longer than until then."""
        while self._inflight:
            with self._wake:
                if not self._done:
                    wait = 0.05 if deadline is None else \
                        min(0.05, deadline - time.perf_counter())
                    if wait <= 0:
                        return
                    self._safe = True
                    try:
                        self._wake.wait(wait)
                    finally:
                        self._safe = False
            while self._done:
                self._inflight -= 1
                self._complete(self._done.popleft())

    def _drain(self) -> None:
        while self._done:
            self._inflight -= 1
            self._complete(self._done.popleft())
        while self._inbox:
            what, port, value = self._inbox.popleft()
            self._deliver(what, port, value)

    def _complete(self, job: Job) -> None:
        """The handler returned: check the contract, then queue its events and its end."""
        live = job.node
        pn = live.plan
        if live.obj is not None:
            live.count += 1
            live.total += job.duration
            live.longest = max(live.longest, job.duration)
            live.tallies.setdefault(job.handler, HandlerTally()).add(job.duration)
            if live.inline is None:
                # the shortest run: on a thread a run's time includes waiting for the GIL
                live.measured += 1
                live.measure = min(live.measure, job.duration)
                if live.measured >= MEASURED_RUNS:
                    live.inline = live.measure < INLINE_BELOW
                    live.measure = math.inf
        if live.disabled:
            return
        if job.breach is not None:  # first, even when the code caught the error and went on
            self._fail(live, job.breach, "contract", job.breach.port)
            return
        if job.error is not None:
            error = job.error
            where = "process" if job.handler == "process" else f"slot {job.handler!r}"
            if isinstance(error, KeyboardInterrupt):
                # the user's interrupt, not the node's fault: it stops the run whatever the
                # policy, and goes on up once the run's state says where it stopped
                interrupted = NodeError(f"node {pn.id!r} was interrupted in {where}",
                                        node=pn.id)
                interrupted.__cause__ = error
                self._fail(live, interrupted, "node-error", None, stop=True)
                raise error
            # anything else node code raises is the node's failure, SystemExit included
            wrapped = NodeError(f"node {pn.id!r} raised in {where}: {describe_error(error)}",
                                node=pn.id)
            wrapped.__cause__ = error
            self._fail(live, wrapped, "node-error", None)
            return
        try:
            end: tuple[str, Any]
            if job.handler == "process":
                end = ("to", outputs(live, job))
            else:
                if job.result is not None:
                    raise ContractError(f"node {pn.id!r}: slot {job.handler!r} returned "
                                        f"{describe(job.result)}; a slot sends by events, not "
                                        f"by returning", node=pn.id, port=job.handler)
                end = ("done", job.key)
            closed = closing(live, job)
        except ContractError as error:
            self._fail(live, error, "contract", error.port)
            return
        if job.events:
            live.pending.extend(("event", e) for e in job.events)
        if closed:
            live.pending.extend(("none", g) for g in closed)
        live.pending.append(end)
        self._advance(live)

    def _activity(self, pn: PlanNode) -> int:
        if pn.activity is None:
            return -1
        active, inactive = pn.activity
        return active if self._marks[active] else inactive

    def _advance(self, live: Live) -> None:
        """Arm the next transition the finished handler owes the net."""
        pn = live.plan
        while live.pending:
            item = live.pending.popleft()
            what, value = item
            live.armed_item = item
            act = self._activity(pn)
            if what == "event":
                event, message = value
                variants = pn.events.get((event, live.job.key if live.job else ""))
                if not variants:
                    continue  # an event without connections: nothing to fire
                found = self._of_this_run(u for a, u in variants if a in (act, -1))
                t = -1 if found is None else found
                if t < 0:
                    self._fail(live, ContractError(
                        f"node {pn.id!r} triggered event {event!r} while inactive; its "
                        f"contract (activity={pn.spec.activity if pn.spec else None!r}) "
                        f"allows events only while active", node=pn.id, port=event),
                        "contract", event)
                    return
                live.armed, live.armed_value = t, message
            elif what == "none":
                t = pn.group_none.get((value, live.job.key if live.job else ""), -1)
                if t < 0:
                    continue  # no member of the group is connected: nothing to close
                live.armed, live.armed_value = t, None
            elif what == "to":
                t = self._to_variant(live, act, value)
                if t < 0:
                    return
                live.armed, live.armed_value = t, value
            else:
                t = pn.slot_done.get(value, -1)
                if t < 0:
                    continue  # the slot's connection was removed while its handler ran
                live.armed, live.armed_value = t, None
            self._arm(live.armed)
            return
        live.armed_item = None
        live.job = None

    def _of_this_run(self, variants: Iterable[int]) -> int | None:
        """The variant whose busy place is the marked one: a run remembers in its busy
        colour what it received when the node forwards activity."""
        busy, marks = self._busy, self._marks
        for t in variants:
            for p in busy[t]:
                if not marks[p]:
                    break
            else:
                return t
        return None

    def _to_variant(self, live: Live, act: int, outputs: dict[str, Any]) -> int:
        pn = live.plan
        choice = tuple(["B" if outputs.get(p) is not None else BOTTOM for p in pn.out_ports])
        t = self._of_this_run(pn.to_variants.get((act, choice), ()))
        if t is not None:  # the common case, first of the keys below
            return t
        for key in ((act, choice), (-1, choice), (act, (BOTTOM,) * len(choice))):
            t = self._of_this_run(pn.to_variants.get(key, ()))
            if t is not None and (key[1] == choice or gate_closed(pn, act)):
                return t
        port = next((p for p, c in zip(pn.out_ports, choice, strict=True) if c == "B"), None)
        self._fail(live, ContractError(f"node {pn.id!r}: the net has no 'to' for the choice "
                                       f"{dict(zip(pn.out_ports, choice, strict=True))} in "
                                       f"its activity state", node=pn.id, port=port),
                   "contract", port)
        return -1

    def _finish_step(self, live: Live, t: int) -> None:
        """A ``to`` or ``done`` fired: put the messages on the connections."""
        self._armed[t] = False
        places = live.plan.to_places.get(t)
        if places:
            outputs = live.armed_value
            vals = self._vals
            for p, port in places:
                vals[p] = outputs[port]
        live.armed, live.armed_item = -1, None
        live.job = None

    def _event_fired(self, live: Live, t: int) -> None:
        pn, vals = live.plan, self._vals
        if pn.kind == "env":
            # a top-level event port: init fires once by itself, the others when fed
            value = live.queue.popleft() if live.queue else None
            if not live.queue and not (pn.port is not None and pn.port.init):
                self._armed[t] = False
            for p in pn.event_places[t]:
                vals[p] = value
            return
        self._armed[t] = False
        for p in pn.event_places[t]:
            vals[p] = live.armed_value
        live.armed, live.armed_item = -1, None
        self._advance(live)

    # -- iterating sub-graphs ----------------------------------------------------------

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

    def _stop_run(self, error: ContractError) -> None:
        """Stop the run for a breach outside node code (an iterating sub-graph node fed
        what it cannot iterate); it is an incident like any, and :meth:`run` raises it."""
        self._incidents.append(Incident(self._steps, error.node or "", error.port, "contract",
                                        str(error), "stopped"))
        self._error = error
        self._stop = True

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

    def _none_fired(self, live: Live, t: int) -> None:
        """The run closed an exclusive group without triggering a member."""
        self._armed[t] = False
        live.armed, live.armed_item = -1, None
        self._advance(live)

    def _tapped(self, taps: list[Tap], t: int) -> None:
        net = self.net
        p = self._post[t][0]
        message = TapMessage(self._steps, self.clock.now(), net.places[p].colour or "",
                             None if net.places[p].colour == BOTTOM else self._vals[p])
        for tap in taps:
            tap._see(message)

    def _fail(self, live: Live, error: PetriflowError, kind: Literal["node-error", "contract"],
              port: str | None, *, stop: bool = False) -> None:
        """Record a node failure and apply the policy (``stop``: whatever the policy)."""
        live.errors += 1
        action: Literal["stopped", "disabled"] = "stopped" if stop or self.on_error == "stop" \
            else "disabled"
        self._incidents.append(Incident(self._steps, live.plan.id, port, kind, str(error),
                                        action))
        live.disabled = True
        live.pending.clear()
        for t in live.plan.starts:
            self._disarm(t)
        if live.armed >= 0:
            self._disarm(live.armed)
        if action == "stopped":
            self._error = error
            self._stop = True

    # -- what node code calls ----------------------------------------------------------

    def _caller(self, k: str) -> Live:
        live = self._live.get(k)
        if live is None:
            raise RunError(f"node {k!r} is no longer in graph {self.graph.name!r}: it was "
                           f"removed by a change", node=k)
        return live

    def _breach(self, live: Live, error: ContractError) -> None:
        """Keep a breach of node code, so that code catching the raised error cannot hide
        it: the running handler's breach ends its run; one outside any handler (from a
        thread of the node's own) reaches the token game through the inbox."""
        job = live.job
        if job is not None and job.running:
            if job.breach is None:
                job.breach = error
            return
        with self._wake:
            self._inbox.append(("breach", live.plan.id, error))
            self._wake.notify_all()

    def _trigger(self, k: str, event: str, value: Any = None) -> None:
        live = self._caller(k)
        try:
            check_trigger(live, event, value)
        except ContractError as error:
            self._breach(live, error)
            raise
        if live.job is None:
            raise AssertionError(f"node {k!r} triggered without a job")
        live.job.events.append((event, value))

    def _publish(self, k: str, port: str, value: Any) -> None:
        live = self._caller(k)
        job = live.job
        outputs = [o.name for o in live.data_outputs]
        error = None
        if not isinstance(port, str) or port not in outputs:
            error = ContractError(f"node {k!r} has no output {describe(port)}; its outputs "
                                  f"are: {', '.join(outputs) or 'none'}", node=k,
                                  port=port if isinstance(port, str) else describe(port))
        elif job is None or job.handler != "process" or not job.running:
            error = ContractError(f"node {k!r} published on {port!r} outside process",
                                  node=k, port=port)
        if error is not None:
            self._breach(live, error)
            raise error
        if job is None:
            raise AssertionError(f"node {k!r} published without a job")
        job.published[port] = value

    # -- parameters --------------------------------------------------------------------

    def _set_param(self, live: Live, name: str, value: Any) -> None:
        with self._param_lock:
            # a new dict, so that a handler reading self.params sees one consistent set
            live.obj.params = {**live.obj.params, name: value}

    def _param_owner(self, node: str, name: str) -> Live:
        live = self._live.get(node)
        if live is None or live.obj is None:
            raise GraphError(f"graph {self.graph.name!r} has no node {node!r}", node=node,
                             rule="unknown-node")
        known = [p.name for p in live.obj.spec.params]
        if name not in known:
            raise GraphError(f"node {node!r} has no parameter {name!r}; its parameters are: "
                             f"{', '.join(known) or 'none'}", node=node, rule="unknown-param")
        return live

    def get_param(self, node: str, name: str) -> Any:
        """The current value of parameter ``name`` of ``node`` (thread-safe)."""
        live = self._param_owner(node, name)
        with self._param_lock:
            return live.obj.params[name]

    def set_param(self, node: str, name: str, value: Any) -> None:
        """Set parameter ``name`` of ``node``; the node's next handler sees it
        (thread-safe).  A value that does not conform to the parameter's declared type is
        refused with a :class:`~petriflow.errors.GraphError` and changes nothing."""
        live = self._param_owner(node, name)
        live.obj.spec.check_param(node, name, value)
        self._set_param(live, name, value)

    # -- the environment: top-level graph ports ----------------------------------------

    def feed(self, port: str, value: Any) -> None:
        """Queue ``value`` for the graph's data input ``port`` (``*O``) or event input
        (``*E``); thread-safe."""
        live = self._live.get("*" + port)
        if live is None or live.plan.port is None or live.plan.port.kind not in ("*O", "*E") \
                or live.plan.port.init:
            inputs = [p.name for p in self.graph.ports.values()
                      if p.kind in ("*O", "*E") and not p.init]
            raise GraphError(f"graph {self.graph.name!r} has no input port {port!r}; its "
                             f"inputs are: {', '.join(inputs) or 'none'}", port=port,
                             rule="unknown-port")
        with self._wake:
            self._inbox.append(("feed", port, value))
            self._wake.notify_all()

    def _deliver(self, what: str, port: str, value: Any) -> None:
        if what == "breach":  # node code broke its contract outside its handlers
            node = self._live.get(port)
            if node is not None and not node.disabled:
                self._fail(node, value, "contract", value.port)
            return
        live = self._live["*" + port]
        live.queue.append(value)
        pn = live.plan
        for t in (*pn.starts, *pn.event_places):
            self._arm(t)

    def received(self, port: str) -> list[Any]:
        """The messages the graph sent out of its output or event port ``port``."""
        return list(self._received.get(port, ()))

    # -- observing ---------------------------------------------------------------------

    @property
    def marking(self) -> Marking:
        """The current marking of :attr:`net`."""
        return Marking(self._marks)

    @property
    def steps(self) -> int:
        """How many transitions fired so far."""
        return self._steps

    @property
    def incidents(self) -> tuple[Incident, ...]:
        """The node failures so far, in order."""
        return tuple(self._incidents)

    def node(self, node_id: str) -> Any:
        """The node object the runtime created for ``node_id``."""
        live = self._live.get(node_id)
        if live is None or live.obj is None:
            raise GraphError(f"graph {self.graph.name!r} has no node {node_id!r}; its nodes "
                             f"are: {', '.join(k for k, v in self._live.items() if v.obj)}",
                             node=node_id, rule="unknown-node")
        return live.obj

    @property
    def record(self) -> Record | RecordFile:
        """The run so far as a :class:`Record` (segments of firing names), or for a record
        streamed to a file, that file (:class:`~petriflow.runtime.RecordFile`) as it is
        now."""
        if not self.recording:
            raise RunError(f"the runtime of {self.graph.name!r} was made with record=False")
        if self._sink is not None:
            return self._sink.snapshot(self._segment_net.describe_marking(self._marks),
                                       [str(i) for i in self._incidents])
        segments = [*self._segments, self._current_segment()]
        return Record(tuple(segments), tuple(str(i) for i in self._incidents))

    def _end_segment(self) -> None:
        if self._sink is not None:
            self._sink.end(self._segment_net.describe_marking(self._marks),
                           [str(i) for i in self._incidents])
        else:
            self._segments.append(self._current_segment())

    def _current_segment(self) -> Segment:
        names, firings = self._segment_net.transitions, self._firings
        if not isinstance(firings, list):
            raise AssertionError("a streamed record keeps no segment in memory")
        return Segment(self._segment_net.name, tuple(names[t].name for t in firings),
                       self._segment_start, self._segment_net.describe_marking(self._marks),
                       self._segment_reason)

    def _is_active(self, k: str) -> bool:
        activity = self._plan.nodes[k].activity
        return activity is not None and bool(self._marks[activity[0]])

    def active_nodes(self) -> frozenset[str]:
        """The nodes whose ``k/active`` place is marked (AFG; empty otherwise)."""
        return frozenset(k for k, pn in self._plan.nodes.items()
                         if pn.activity is not None and self._marks[pn.activity[0]])

    @property
    def nets(self) -> tuple[Net, ...]:
        """The net of each segment of :attr:`record` (one per graph change), for
        :func:`~petriflow.runtime.replay`."""
        return (*self._nets, self._segment_net)

    def change(self, graph: Graph) -> None:
        """Go on with ``graph`` (the running graph with nodes and connections added or
        removed, dissertation section 9.2): recompile, and carry the marking over.

        Call it between :meth:`run` calls.  Nodes with the same id and type keep their
        objects, profiles and unfinished handlers; places with the same name keep their
        tokens and messages; new elements start as in the new net's initial marking.  A
        connection added to an output (or event) that has already sent to its siblings and
        waits for their notifications receives ``⊥``, as CS::APEX does (or, when the
        connection can carry no ``⊥``, counts as already notified).  The record starts a new
        segment of the new net from the carried-over marking (:attr:`nets` gives the nets).
        A change the runtime cannot carry over consistently raises ``RunError`` and changes
        nothing.
        """
        if self._running:
            raise RunError("change the graph between runs: stop the run first")
        if self._inflight:
            running = [k for k, live in self._live.items() if live.job is not None
                       and live.job.running] or ["(one waiting for its thread)"]
            raise RunError(f"change the graph when no handler runs: the last run ended with "
                           f"node {running[0]!r} still running; run on until it returns",
                           node=running[0])
        if not isinstance(graph, Graph):
            raise RunError(f"change needs a Graph, got {type(graph).__name__}")
        new = compile_graph(graph, colours=True)
        marks, vals = carry(self.net, self._marks, self._vals, new)
        self._end_segment()
        self._nets.append(self._segment_net)
        self._timers.clear()
        self.graph = graph
        self._install(new, marks, vals, self._live)

    def reset_activity(self) -> None:
        """Make every node inactive without restarting, as CS::APEX's reset does.

        Tokens already on their way keep their modifiers.  The change is made outside the
        token game, so the record starts a new segment from the new marking.
        """
        if self._running and self.scheduler == "threaded":
            raise RunError("reset_activity while a threaded run is going: stop it first")
        self._end_segment()
        for pn in self._plan.nodes.values():
            if pn.activity is not None and self._marks[pn.activity[0]]:
                self._set_tokens(pn.activity[0], 0)
                self._set_tokens(pn.activity[1], 1)
        self._begin_segment(self.net.describe_marking(self._marks), "reset-activity")

    def profile(self) -> dict[str, NodeProfile]:
        """Per node: how often its code ran and for how long."""
        return {k: NodeProfile(k, v.count, v.total, v.longest, v.errors,
                               {h: t.profile(h) for h, t in v.tallies.items()})
                for k, v in self._live.items() if v.obj is not None}

    def tap(self, connection: str, *, maxlen: int | None = 1000,
            callback: Callable[[TapMessage], None] | None = None) -> Tap:
        """Watch the tokens entering ``connection`` (its id, ``src.port->dst.port``)."""
        if connection not in self._plan.connections:
            raise GraphError(f"graph {self.graph.name!r} has no connection {connection!r}; "
                             f"its connections are: {', '.join(self._plan.connections)}",
                             rule="unknown-connection")
        tap = Tap(connection, maxlen, callback)
        taps = self._taps.setdefault(connection, [])
        taps.append(tap)
        for t, _ in self._plan.conn_inputs.get(connection, ()):
            self._hooks[t] = partial(self._tapped, taps)
        self._fuse_steps()
        return tap

    def snapshot(self) -> Snapshot:
        """The marking in graph terms: each node's state and each connection's token."""
        marks, net = self._marks, self.net
        nodes = {}
        for k, pn in self._plan.nodes.items():
            if pn.kind != "node":
                continue
            live = self._live[k]
            active = None if pn.activity is None else bool(marks[pn.activity[0]])
            if live.disabled:
                state: Literal["idle", "running", "waiting", "disabled"] = "disabled"
            elif live.job is not None:
                state = "running"
            elif any(marks[net.place_index[n]] for n in (f"{k}/sent", f"{k}/notify")
                     if n in net.place_index):
                state = "waiting"
            else:
                state = "idle"
            handler = None if live.job is None else live.job.handler
            nodes[k] = NodeState(state, handler, active)
        conns: dict[str, ConnectionState] = {c: ConnectionState("empty", None, None)
                                             for c in self._plan.connections}
        for i, p in enumerate(net.places):
            if not marks[i] or p.element not in conns:
                continue
            if p.role in ("in", "buf", "out"):
                message = None if p.colour == BOTTOM else self._vals[i]
                conns[p.element] = ConnectionState(p.role, p.colour, message)  # type: ignore[arg-type]
            elif p.role in ("nin", "nback") and conns[p.element].stage == "empty":
                conns[p.element] = ConnectionState("notifying", None, None)
        return Snapshot(self._steps, self.clock.now(), nodes, conns,
                        net.describe_marking(marks))
