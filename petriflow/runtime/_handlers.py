"""Who runs a handler: a node's run-time state, one run of a handler, and the threads.

The sequential scheduler runs every handler on the token-game thread; the threaded one
hands a handler to the :class:`Worker` of the node's thread group unless the node is
short enough to run inline (:data:`INLINE_BELOW`).  A :class:`Job` carries one run's
arguments and results between the two threads; a :class:`Live` node holds what the runtime
keeps about a node beside its static :class:`~petriflow.runtime._plan.PlanNode`.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from petriflow.errors import ContractError
from petriflow.graph import Event, Output
from petriflow.runtime._clock import Clock
from petriflow.runtime._plan import PlanNode
from petriflow.runtime._report import HandlerTally

if TYPE_CHECKING:
    from petriflow.runtime._calls import NodeCalls
    from petriflow.runtime._jobs import Jobs

__all__ = ["DEADLINE_FLOOR", "DEADLINE_PERIODS", "INLINE_BELOW", "MEASURED_RUNS",
           "SETTLE_GRACE", "WATCHDOG_IDLE", "Context", "Iteration", "Job", "Live", "Watchdog",
           "Worker"]

#: Seconds of wall time a threaded run that ends by its duration (or by a Ctrl-C) still
#: waits for the handlers under way; a handler that runs on past it is left running.
SETTLE_GRACE = 0.1

#: The threaded scheduler runs a node's handlers on the token-game thread while they take
#: less than this many seconds (handing one to a thread costs tens of microseconds, more
#: than a short handler takes), after measuring its first ``MEASURED_RUNS`` on its thread
#: (the shortest of them counts).
INLINE_BELOW = 2e-4
MEASURED_RUNS = 3

#: A rated node's default deadline: this many periods of its rate, and at least
#: ``DEADLINE_FLOOR`` seconds (a handler's time is wall time, whatever the clock).
DEADLINE_PERIODS = 10
DEADLINE_FLOOR = 1.0


@dataclass(slots=True)
class Job:
    """One execution of one handler, and what it produced."""

    node: Live
    handler: str  # "process" or the slot name
    key: str  # "process" or "s[c]": the handler key of the event transitions
    args: tuple[Any, ...]
    result: Any = None
    error: BaseException | None = None
    #: what the run published (``None`` until it does: most runs never publish)
    published: dict[str, Any] | None = None
    #: the events the run triggered, in order (a tuple: most runs trigger none)
    events: tuple[tuple[str, Any], ...] = ()
    duration: float = 0.0
    running: bool = False
    #: when the handler began (``time.perf_counter``), for a handler still running
    began: float = 0.0
    #: the first contract breach of this run's node code (kept even if the code caught the
    #: ContractError it raised, so that a breach is never lost)
    breach: ContractError | None = None
    #: the run went past its node's deadline (reported once)
    overrun: bool = False


@dataclass(slots=True)
class Live:
    """A node's run-time state beside its static :class:`PlanNode`."""

    plan: PlanNode
    obj: Any = None
    call: Callable[..., Any] | None = None
    group: str = ""
    rate: float | None = None
    job: Job | None = None
    pending: deque[tuple[str, Any]] = field(default_factory=deque)
    armed: int = -1
    armed_value: Any = None
    #: the pending item ``armed`` came from (re-armed in the new net after a change)
    armed_item: tuple[str, Any] | None = None
    disabled: bool = False
    count: int = 0
    total: float = 0.0
    longest: float = 0.0
    errors: int = 0
    #: the runs of each handler apart (``process``, slot names), for the profile
    tallies: dict[str, HandlerTally] = field(default_factory=dict)
    queue: deque[Any] = field(default_factory=deque)
    #: ti variant -> places of the positional arguments of process (the none-slot for
    #: an unconnected input or a ⊥), (place, parameter) of parameter inputs, and the input
    #: places whose messages the run takes (emptied once read)
    args: dict[int, tuple[tuple[int, ...], tuple[tuple[int, str], ...], tuple[int, ...]]] = \
        field(default_factory=dict)
    data_outputs: tuple[Output, ...] = ()
    param_outputs: tuple[tuple[str, str], ...] = ()
    #: threaded scheduler: run handlers on the token-game thread (``None``: not known yet,
    #: measured on the node's thread; see :data:`INLINE_BELOW`)
    inline: bool | None = None
    #: the node type or its group fixed ``inline`` (it is not measured)
    declared: bool = False
    #: runs measured on the node's thread, and their seconds, while ``inline`` is unknown
    measured: int = 0
    #: seconds a handler may run before it is reported as an overrun (``None``: no limit)
    deadline: float | None = None
    measure: float = math.inf
    #: handler -> the events its contract lets it trigger (worked out on first use)
    may: dict[str, tuple[Event, ...]] = field(default_factory=dict)


@dataclass(slots=True)
class Iteration:
    """One run of an iterating sub-graph node: its lists, the next element, the results."""

    lists: dict[str, list[Any]]
    length: int
    index: int = 0
    gathered: dict[str, list[Any]] = field(default_factory=dict)


class Context:
    """The :class:`~petriflow.graph.NodeContext` a runtime installs on each node object."""

    __slots__ = ("_runtime", "node_id")

    def __init__(self, runtime: NodeCalls, node_id: str) -> None:
        self._runtime = runtime
        self.node_id = node_id

    @property
    def clock(self) -> Clock:
        return self._runtime.clock

    def trigger(self, event: str, value: Any) -> None:
        self._runtime._trigger(self.node_id, event, value)

    def publish(self, output: str, value: Any) -> None:
        self._runtime._publish(self.node_id, output, value)

    def is_active(self) -> bool:
        return self._runtime._is_active(self.node_id)


class Worker(threading.Thread):
    """One thread group: runs the handlers of its nodes one at a time, in order."""

    def __init__(self, name: str, runtime: Jobs) -> None:
        super().__init__(name=f"petriflow-{name}", daemon=True)
        self.jobs: deque[Job | None] = deque()
        self.ready = threading.Semaphore(0)
        self.runtime = runtime
        #: a handler of this thread runs now (read by close, which must not wait for it)
        self.busy = False

    def submit(self, job: Job | None) -> None:
        self.jobs.append(job)
        self.ready.release()

    def run(self) -> None:
        while True:
            self.ready.acquire()
            job = self.jobs.popleft()
            if job is None:
                return
            self.busy = True
            self.runtime._execute(job)
            self.busy = False
            self.runtime._finished(job)
            del job  # waiting for the next one, the thread holds no message of this run


#: Seconds a watchdog waits for the next run before its thread ends (a later run starts a
#: new one): a program that runs a graph in many short calls keeps one thread, and runtimes
#: that are dropped without :meth:`~petriflow.runtime.Runtime.close` leave none behind.
WATCHDOG_IDLE = 1.0


class Watchdog(threading.Thread):
    """Looks every ``interval`` seconds for handlers past their node's deadline while a run
    goes on (on its own thread, so that a handler that never returns is reported too).

    One watchdog serves the runs of a runtime one after the other (starting a thread per
    run cost more than half a millisecond a call).  :meth:`watch` and :meth:`rest` bracket
    a run; once :meth:`rest` returned the watchdog reports nothing until the next
    :meth:`watch`.  After :data:`WATCHDOG_IDLE` seconds without a run its thread ends, and
    :meth:`watch` says so by returning ``False``: the caller starts a new watchdog.
    """

    def __init__(self, runtime: Jobs) -> None:
        super().__init__(name="petriflow-watchdog", daemon=True)
        self.runtime = runtime
        self.interval = 0.25
        self.watching = threading.Event()
        self.halt = threading.Event()
        #: held while the watchdog looks, and to start or end a run's watch
        self.lock = threading.Lock()
        self.ended = False

    def watch(self, interval: float) -> bool:
        """Watch the run that starts now, looking every ``interval`` seconds; ``False`` if
        this watchdog's thread has ended (or is ending) and a new one is needed."""
        with self.lock:
            if self.ended:
                return False
            self.interval = interval
            self.watching.set()
            return True

    def rest(self) -> None:
        """The run is over: report nothing more until the next :meth:`watch`."""
        with self.lock:
            self.watching.clear()

    def stop(self) -> None:
        self.halt.set()
        self.watching.set()  # wake it, so that it sees the halt
        self.join()

    def run(self) -> None:
        while True:
            if not self.watching.wait(WATCHDOG_IDLE):
                with self.lock:
                    if not self.watching.is_set():
                        self.ended = True
                        return
            while not self.halt.wait(self.interval):
                with self.lock:
                    if not self.watching.is_set():
                        break
                    self.runtime._overdue()
            if self.halt.is_set():
                with self.lock:
                    self.ended = True
                return
