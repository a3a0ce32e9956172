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

This module holds :class:`Runtime` itself: making one, a run's start and end (``run``,
``stop``, ``close``, Ctrl-C).  Its other methods live in base classes, one for each concern
and each built on the one below it (a layer calls only what it or a lower layer defines).
The firing loop caches its tables in local variables and the hooks are bound once, at
set-up, so the layering adds no lookup per firing.  From the bottom up:

- ``_state``: what a run keeps, and the enabled list's operations;
- ``_segments``: what the record holds, a segment per net;
- ``_owed``: what a handler's run owes the net once it returns, and what a failure does;
- ``_iterate``: how an iterating sub-graph node walks its lists;
- ``_calls``: what node code calls on ``self``;
- ``_jobs``: how a handler's run starts, where it runs, how its result comes back;
- ``_firing``: how a step fires (the hot loop, fused steps, idling);
- ``_observe``: the public queries (marking, profile, taps, snapshot);
- ``_setup``: how a compiled net becomes the tables and hooks a run fires from;
- ``_control``: the public controls (parameters, feed, change, reset of activity).

Beside them: ``_plan`` (the static tables of a net), ``_handlers`` (who runs a handler:
jobs, live nodes, threads), ``_contract`` (what a node promised), ``_change`` (carrying a
marking over a live change), ``_record`` and ``_stream`` (records in memory and on file).
"""

from __future__ import annotations

import contextlib
import os
import random
import signal
import threading
import time
from collections import deque
from collections.abc import Iterable, Iterator, Mapping

from petriflow.compile import compile_graph
from petriflow.errors import RunError
from petriflow.graph import Graph
from petriflow.runtime._clock import Clock, RealClock
from petriflow.runtime._control import Control
from petriflow.runtime._handlers import SETTLE_GRACE, Watchdog
from petriflow.runtime._report import Reason, RunReport
from petriflow.runtime._state import Policy, Scheduler
from petriflow.runtime._stream import RecordWriter

__all__ = ["Runtime"]


class Runtime(Control):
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
        self.clock = clock if clock is not None else RealClock()
        self.on_error = on_error
        self.recording = record is not False
        #: where the record streams to (``None``: it is kept in memory)
        self._sink = None
        self.fused = fused
        self._rng = random.Random(seed)
        self._watchdog = None
        self._param_lock = threading.Lock()
        self._stop = False
        self._interrupted = False
        #: the token-game thread is in node code or waiting, not inside a firing: a second
        #: Ctrl-C may raise there without breaking the marking or the record
        self._safe = False
        self._error = None
        self._incidents = []
        self._segments = []
        self._taps = {}
        self._timers = []
        self._timer_seq = 0
        self._workers = {}
        self._done = deque()
        self._inbox = deque()
        self._wake = threading.Condition()
        self._inflight = 0
        self._running, self._waits = False, True
        self._steps = 0
        self._received = {}
        self._iterations = {}
        self._rates = dict(rates or {})
        self._deadlines = dict(deadlines or {})
        self._groups = {g: tuple(ks) for g, ks in (groups or {}).items()}
        self._nets = []
        net = compile_graph(graph, colours=True)
        if not isinstance(record, bool):
            self._sink = RecordWriter(record)
        try:
            self._install(net, None, None, {})
        except BaseException:
            if self._sink is not None:  # no run, no record
                self._sink.discard()
            raise

    def run(self, steps: int | None = None, duration: float | None = None, *,
            wait: bool = True) -> RunReport:
        """Fire transitions until ``steps`` firings, ``duration`` seconds of the clock,
        :meth:`stop`, a stopping failure, or a marking where nothing can happen any more.

        With ``wait=False`` it also returns (reason ``"waiting"``) where it would sleep
        until a rated node is due (:attr:`next_timer`): for a caller that waits on
        something else meanwhile, as a deployed part waits on the other parts' tokens.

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
        self._ready()
        clock = self.clock
        began, wall = clock.now(), time.perf_counter()
        with self._graceful_interrupt():
            fired, reason = self._slice(-1 if steps is None else steps,
                                        None if duration is None else began + duration, wait)
        running = tuple(k for k, live in self._live.items()
                        if live.job is not None and live.job.running) if self._threaded else ()
        return RunReport(fired, reason, clock.now() - began, time.perf_counter() - wall,
                         running)

    def _slice(self, limit: int, until: float | None, wait: bool,
               ) -> tuple[int, Reason]:
        """:meth:`run` below its argument checks, its Ctrl-C handling and its report: fire
        up to ``limit`` transitions (``-1``: no limit) until ``until`` on the clock; the
        count fired and the reason.

        A deployed part calls it once per slice of its token game, most often for the few
        firings one arriving token enables: it handles Ctrl-C itself, reads only the
        reason, and would pay the report and the signal look-up of ``run`` on every token.
        """
        self._ready()
        self._running, self._stop, self._interrupted = True, False, False
        self._waits = wait
        if self._threaded:
            self._start_workers()
        base = self._steps
        watchdog = None
        if self._limits:
            watchdog = self._watchdog
            interval = min(0.25, max(0.005, min(self._limits) / 4))
            if watchdog is None or not watchdog.watch(interval):
                watchdog = self._watchdog = Watchdog(self)
                watchdog.start()
                watchdog.watch(interval)
        try:
            fired, reason = self._loop(limit, until)
            self._steps = base + fired
            bounded = reason == "duration" or self._interrupted
            self._settle(time.perf_counter() + SETTLE_GRACE if bounded else None)
        finally:
            self._running = False
            if watchdog is not None:
                watchdog.rest()
        if self._interrupted:
            self._interrupted = False
            raise KeyboardInterrupt
        if self._error is not None:
            raise self._error
        return fired, reason

    def _ready(self) -> None:
        """Raise the ``RunError`` of a runtime that cannot run now (failed, or running)."""
        if self._error is not None:
            raise RunError(f"the run of {self.graph.name!r} stopped after an error: "
                           f"{self._error}")
        if self._running:
            raise RunError(f"the graph {self.graph.name!r} is running already")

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
        if self._watchdog is not None:
            self._watchdog.stop()
            self._watchdog = None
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
