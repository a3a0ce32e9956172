"""Clocks: simulated time moves only when told, real time by itself."""

from __future__ import annotations

import threading

import pytest

from petriflow.errors import RunError
from petriflow.runtime import Clock, RealClock, SimClock


def test_simulated_time_moves_only_forward_and_only_when_told() -> None:
    clock = SimClock(1.0)
    assert clock.now() == 1.0
    clock.sleep_until(0.5)
    assert clock.now() == 1.0
    clock.sleep_until(3.0)
    clock.advance(0.25)
    assert clock.now() == 3.25
    with pytest.raises(RunError, match="forward only"):
        clock.advance(-1)
    assert isinstance(clock, Clock) and isinstance(RealClock(), Clock)


def test_simulated_time_is_safe_to_advance_from_several_threads() -> None:
    clock = SimClock()
    threads = [threading.Thread(target=lambda: [clock.advance(0.5) for _ in range(1000)])
               for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert clock.now() == 2000.0


def test_the_real_clock_sleeps_until_the_time_has_come() -> None:
    clock = RealClock()
    start = clock.now()
    clock.sleep_until(start + 0.02)
    assert clock.now() >= start + 0.02
    clock.sleep_until(start)  # in the past: returns at once
