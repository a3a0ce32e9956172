"""What a run keeps, and how the enabled list follows the marking.

The lowest layer of :class:`~petriflow.runtime.Runtime` (``_runtime`` says how the layers
stack): the state every concern of the runtime shares, declared in one place, and the few
operations on the hot path's tables that the others use outside the firing loop (arming and
disarming a transition, setting a place's tokens from outside the token game, a timer).
The firing loop itself (``_firing``) keeps the same tables with local variables.
"""

from __future__ import annotations

import heapq
import random
import threading
from collections import deque
from collections.abc import Callable, Mapping
from typing import Any, Literal

from petriflow.errors import PetriflowError, RunError
from petriflow.graph import Graph
from petriflow.nets import Net
from petriflow.runtime._clock import Clock
from petriflow.runtime._compiled import CompiledStep, unlist
from petriflow.runtime._handlers import Iteration, Job, Live, Watchdog, Worker
from petriflow.runtime._plan import Fused, Plan
from petriflow.runtime._record import Segment
from petriflow.runtime._report import Incident, Tap
from petriflow.runtime._stream import RecordWriter

Scheduler = Literal["sequential", "threaded"]
Policy = Literal["stop", "disable"]

__all__ = ["State"]


class State:
    """The shared state of a run and the enabled list's operations (see the module)."""

    # what the Runtime was made with
    graph: Graph
    scheduler: Scheduler
    seed: int
    clock: Clock
    on_error: Policy
    recording: bool
    fused: bool
    _threaded: bool
    _rng: random.Random
    _rates: dict[str, float]
    _deadlines: dict[str, float]
    _groups: dict[str, tuple[str, ...]]
    # the net and its static tables (set by ``_install``, again after a change)
    net: Net
    _plan: Plan
    _pre: list[tuple[int, ...]]
    _post: list[tuple[int, ...]]
    _needers: list[tuple[int, ...]]
    _moves: list[tuple[tuple[int, int], ...]]
    _busy: list[tuple[int, ...]]
    _hooks: list[Callable[[int], None] | None]
    _code: list[bool]
    _steps_of: list[Fused | None]
    #: per transition, the places whose message its firing moved on (emptied at once)
    _clears: list[tuple[int, ...]]
    #: per transition, its firing (its fused step's) compiled; ``None`` with ``fused=False``
    _compiled: list[CompiledStep] | None
    # the token game: marking, messages and the enabled list
    _marks: list[int]
    _vals: list[Any]
    _missing: list[int]
    _armed: list[bool]
    _pos: list[int]
    _sched: list[int]
    _forced: deque[int]
    _steps: int
    _timers: list[tuple[float, int, str]]
    _timer_seq: int
    # the nodes, their handlers and the threads
    _live: dict[str, Live]
    _limits: list[float]
    _iterations: dict[str, Iteration]
    _workers: dict[str, Worker]
    #: reports handlers past their deadline during runs (started by the first run needing it)
    _watchdog: Watchdog | None
    _done: deque[Job]
    _inbox: deque[tuple[str, str, Any]]
    _wake: threading.Condition
    _inflight: int
    _param_lock: threading.Lock
    # how the run goes and ends
    _running: bool
    #: the run under way sleeps to its next timer when nothing else can happen
    _waits: bool
    _stop: bool
    _interrupted: bool
    _safe: bool
    _error: PetriflowError | None
    _incidents: list[Incident]
    # what is observed and recorded
    _taps: dict[str, list[Tap]]
    _received: dict[str, deque[Any]]
    _sink: RecordWriter | None
    _segments: list[Segment]
    _nets: list[Net]
    _firings: list[int] | RecordWriter
    _segment_start: Mapping[str, int] | None
    _segment_reason: str
    _segment_net: Net

    def _add(self, t: int) -> None:
        self._pos[t] = len(self._sched)
        self._sched.append(t)

    def _remove(self, t: int) -> None:
        unlist(t, self._pos, self._sched)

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

    def _schedule(self, k: str, when: float) -> None:
        self._timer_seq += 1
        heapq.heappush(self._timers, (when, self._timer_seq, k))

    def _unsafe(self, p: int, count: int, t: int) -> RunError:
        return RunError(f"place {self.net.places[p].name!r} holds {count} tokens "
                        f"after {self.net.transitions[t].name!r}: the graph's net is not "
                        f"1-safe (run 'petriflow check' on it)")
