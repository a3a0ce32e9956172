"""What a run reports: incidents, per-node profiles, taps, snapshots and the run summary."""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

__all__ = ["ConnectionState", "HandlerProfile", "HandlerTally", "Incident", "NodeProfile",
           "NodeState", "RunReport", "Snapshot", "Tap", "TapMessage"]


@dataclass(frozen=True, slots=True)
class Incident:
    """A node failure the runtime caught: at firing ``step``, ``node`` (and ``port`` for a
    contract breach) failed with ``error``; ``action`` is what the policy did
    (``"stopped"`` the run or ``"disabled"`` the node).  An ``"overrun"`` (a handler still
    running past its node's deadline) is ``"reported"`` while it happens; the handler runs
    on."""

    step: int
    node: str
    port: str | None
    kind: Literal["node-error", "contract", "overrun"]
    message: str
    action: Literal["stopped", "disabled", "reported"]

    def __str__(self) -> str:
        return f"step {self.step}: {self.kind} in node {self.node!r}: {self.message} " \
               f"({self.action})"


@dataclass(frozen=True, slots=True)
class HandlerProfile:
    """Runs and durations (seconds) of one handler of a node: ``process`` or a slot."""

    handler: str
    count: int
    total: float
    max: float

    @property
    def mean(self) -> float:
        """The mean duration of one run (0 when it never ran)."""
        return self.total / self.count if self.count else 0.0


class HandlerTally:
    """What the runtime counts for one handler while it runs (not thread-safe: the
    token-game thread alone adds to it)."""

    __slots__ = ("count", "longest", "total")

    def __init__(self) -> None:
        self.count, self.total, self.longest = 0, 0.0, 0.0

    def add(self, duration: float) -> None:
        """One more run that took ``duration`` seconds."""
        self.count += 1
        self.total += duration
        if duration > self.longest:
            self.longest = duration

    def profile(self, handler: str) -> HandlerProfile:
        """The tally so far, as a value."""
        return HandlerProfile(handler, self.count, self.total, self.longest)


@dataclass(frozen=True, slots=True)
class NodeProfile:
    """Execution counts and durations (seconds, measured around the node's own code) of one
    node, like the profiling panel of CS::APEX: ``count``, ``total`` and ``max`` over all
    its runs, ``handlers`` apart per handler (``process`` and each slot).

    >>> p = NodeProfile("k", 3, 0.3, 0.2, 0, {"process": HandlerProfile("process", 2, 0.1,
    ...                 0.06), "reset": HandlerProfile("reset", 1, 0.2, 0.2)})
    >>> p.process_runs, p.slot_runs, round(p.mean, 2)
    (2, 1, 0.1)
    """

    node: str
    count: int
    total: float
    max: float
    errors: int
    handlers: Mapping[str, HandlerProfile] = field(
        default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        object.__setattr__(self, "handlers", MappingProxyType(dict(self.handlers)))

    @property
    def mean(self) -> float:
        """The mean duration of one execution (0 when the node never ran)."""
        return self.total / self.count if self.count else 0.0

    @property
    def process_runs(self) -> int:
        """How often ``process`` ran."""
        found = self.handlers.get("process")
        return 0 if found is None else found.count

    @property
    def slot_runs(self) -> int:
        """How often any of its slot handlers ran."""
        return sum(h.count for name, h in self.handlers.items() if name != "process")


@dataclass(frozen=True, slots=True)
class TapMessage:
    """One token seen on a tapped connection: its firing ``step``, clock ``time``,
    ``colour`` (``B``, ``B+``, ``E``, ``⊥`` ...) and ``message`` (``None`` for ``⊥``)."""

    step: int
    time: float
    colour: str
    message: Any


class Tap:
    """The tokens entering one connection (its ``c/i`` firings), newest last.

    Keeps the last ``maxlen`` messages (all when ``None``) and calls ``callback`` with each
    :class:`TapMessage` on the token-game thread.
    """

    def __init__(self, connection: str, maxlen: int | None = None,
                 callback: Callable[[TapMessage], None] | None = None) -> None:
        self.connection = connection
        self.callback = callback
        self._messages: deque[TapMessage] = deque(maxlen=maxlen)
        self._lock = threading.Lock()
        self.count = 0

    def _see(self, message: TapMessage) -> None:
        with self._lock:
            self._messages.append(message)
            self.count += 1
        if self.callback is not None:
            self.callback(message)

    @property
    def messages(self) -> tuple[TapMessage, ...]:
        """The kept messages, oldest first."""
        with self._lock:
            return tuple(self._messages)

    def __repr__(self) -> str:
        return f"Tap({self.connection!r}, count={self.count})"


@dataclass(frozen=True, slots=True)
class NodeState:
    """A node in a snapshot: ``state`` is ``idle`` (may run when its inputs arrive),
    ``running`` (a handler runs or finishes), ``waiting`` (sent, waiting for the
    notifications), ``disabled``; ``handler`` names the running handler; ``active`` is its
    activity (``None`` outside an AFG)."""

    state: Literal["idle", "running", "waiting", "disabled"]
    handler: str | None
    active: bool | None


@dataclass(frozen=True, slots=True)
class ConnectionState:
    """A connection in a snapshot: where its token is (``empty``, ``in``, ``buf``, ``out``,
    or ``notifying`` while the notification travels back), its ``colour`` and
    ``message``."""

    stage: Literal["empty", "in", "buf", "out", "notifying"]
    colour: str | None
    message: Any


@dataclass(frozen=True, slots=True)
class Snapshot:
    """The marking in graph terms at one firing ``step`` (``marking``: marked places)."""

    step: int
    time: float
    nodes: Mapping[str, NodeState]
    connections: Mapping[str, ConnectionState]
    marking: Mapping[str, int]

    def __post_init__(self) -> None:
        for name in ("nodes", "connections", "marking"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))


#: why a run returned (see :class:`RunReport`)
Reason = Literal["steps", "duration", "dead", "stopped", "error", "waiting"]


@dataclass(frozen=True, slots=True)
class RunReport:
    """What one call of :meth:`Runtime.run` did: ``steps`` firings, why it ended
    (``reason``: ``steps``, ``duration``, ``dead``, ``stopped``, ``error``, and ``waiting``
    when ``run(wait=False)`` would have slept to a timer), how long it
    took on the runtime's clock (``duration``) and on the wall clock (``wall``), and the
    nodes whose handler was still running on its thread when it returned (``running``:
    the threaded scheduler does not wait for a handler past its duration)."""

    steps: int
    reason: Reason
    duration: float
    wall: float
    running: tuple[str, ...] = ()
