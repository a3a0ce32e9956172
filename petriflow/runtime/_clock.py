"""Clocks: the time rated sources and delays run by.

:class:`RealClock` is the wall clock (``time.monotonic``); :class:`SimClock` is simulated
time that moves only when told to, so tests and the simulator run as fast as the machine
allows and are reproducible.  A runtime with a simulated clock advances it to the next due
source whenever nothing else can happen: computation takes no simulated time.
"""

from __future__ import annotations

import threading
import time
from typing import Protocol, runtime_checkable

from petriflow.errors import RunError

__all__ = ["Clock", "RealClock", "SimClock"]


@runtime_checkable
class Clock(Protocol):
    """What the runtime needs of a clock: the time in seconds, and a way to wait."""

    def now(self) -> float:
        """The current time in seconds (any origin; only differences matter)."""
        ...

    def sleep_until(self, when: float) -> None:
        """Return once :meth:`now` is at least ``when`` (a simulated clock jumps there)."""
        ...


class RealClock:
    """The monotonic wall clock.

    >>> clock = RealClock()
    >>> a = clock.now(); clock.sleep_until(a + 0.001); clock.now() >= a + 0.001
    True
    """

    def now(self) -> float:
        """Seconds of ``time.monotonic``."""
        return time.monotonic()

    def sleep_until(self, when: float) -> None:
        """Sleep until ``when`` (returns at once when it has passed)."""
        delay = when - time.monotonic()
        if delay > 0:
            time.sleep(delay)

    def __repr__(self) -> str:
        return "RealClock()"


class SimClock:
    """Simulated time: starts at ``start`` and moves only by :meth:`advance` or
    :meth:`sleep_until`; safe to read from several threads.

    >>> clock = SimClock()
    >>> clock.sleep_until(2.5); clock.now()
    2.5
    >>> clock.advance(0.5); clock.now()
    3.0
    """

    def __init__(self, start: float = 0.0) -> None:
        self._now = float(start)
        self._lock = threading.Lock()

    def now(self) -> float:
        """The simulated time."""
        return self._now

    def advance(self, seconds: float) -> None:
        """Move the time forward by ``seconds`` (>= 0)."""
        if not seconds >= 0:
            raise RunError(f"a simulated clock moves forward only; got advance({seconds!r})")
        with self._lock:
            self._now += seconds

    def sleep_until(self, when: float) -> None:
        """Jump to ``when`` if it lies ahead (time never goes back)."""
        with self._lock:
            if when > self._now:
                self._now = float(when)

    def __repr__(self) -> str:
        return f"SimClock({self._now!r})"
