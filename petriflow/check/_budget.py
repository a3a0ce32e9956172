"""The limits of a search (states, time, memory, depth) and its progress line.

The memory a search holds is what the process's resident size grew by since it started
(``/proc/self/statm``, :func:`resident_bytes`); by default a search may add half of what
the machine has available (:func:`default_max_memory`).
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from typing import TextIO

from petriflow.errors import CheckError

__all__ = ["Budget", "default_max_memory", "resident_bytes"]

#: Progress appears on stderr once a run has lasted this long (``progress=None``).
_PROGRESS_AFTER = 3.0
_PROGRESS_EVERY = 2.0


#: The share of the memory available at the start that a search may add by default: the
#: rest covers what a level's merge holds for a moment between two budget checks (a copy
#: and a sort of the level's keys) and whatever else the machine runs meanwhile.
_DEFAULT_MEMORY_SHARE = 0.5


def _available_bytes() -> int:
    """The memory available now (``MemAvailable``, else physical memory, else 4 GiB)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError):
        return 4 << 30


def default_max_memory() -> int:
    """Half the memory available now: what a search may add to the process's resident size."""
    return int(_available_bytes() * _DEFAULT_MEMORY_SHARE)


try:
    _PAGE = os.sysconf("SC_PAGE_SIZE")
except (ValueError, OSError, AttributeError):
    _PAGE = 4096


def _statm_resident() -> int | None:
    try:
        with open("/proc/self/statm", "rb") as f:
            return int(f.read().split()[1]) * _PAGE
    except (OSError, IndexError, ValueError):
        return None


_HAS_STATM = _statm_resident() is not None


def resident_bytes() -> int:
    """The resident memory of this process now, in bytes.

    Read from ``/proc/self/statm``; where there is none, the peak resident size so far
    (``getrusage``), which never undercounts the present one.

    >>> resident_bytes() > 0
    True
    """
    if _HAS_STATM:
        now = _statm_resident()
        if now is not None:
            return now
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    # Linux and the BSDs give kilobytes, macOS bytes.
    return int(peak if sys.platform == "darwin" else peak * 1024)


# -- budgets and progress --------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Budget:
    """The limits of one search, validated once."""

    max_states: int | None = None
    timeout: float | None = None
    max_memory: int | None = None
    max_depth: int | None = None
    #: a probe's second timeout: once past ``settle_states`` states the search stops after
    #: ``settle_timeout`` seconds, so that a space that small is settled whatever the load
    #: of the machine (``timeout`` still bounds the whole search)
    settle_states: int = 0
    settle_timeout: float | None = None

    @classmethod
    def of(
        cls,
        max_states: int | None = None,
        timeout: float | None = None,
        max_memory: int | None = None,
        max_depth: int | None = None,
    ) -> Budget:
        for name, value in (("max_states", max_states), ("max_memory", max_memory),
                            ("max_depth", max_depth)):
            if value is not None and (not isinstance(value, int) or isinstance(value, bool)
                                      or value < 1):
                raise CheckError(f"{name}={value!r} is not a budget; give an int >= 1 or None")
        if timeout is not None and (isinstance(timeout, bool)
                                    or not isinstance(timeout, int | float)
                                    or not timeout > 0):
            raise CheckError(f"timeout={timeout!r} is not a budget; give seconds > 0 or None")
        memory = default_max_memory() if max_memory is None else max_memory
        return cls(max_states, None if timeout is None else float(timeout), memory, max_depth)


class _Progress:
    """Prints ``states, states/s, frontier`` on stderr when a run lasts (or when asked)."""

    def __init__(self, mode: bool | None, start: float, stream: TextIO | None = None) -> None:
        self.mode = mode
        self.start = start
        self.stream = stream
        self.last = start
        self.printed = False

    def update(self, states: int, frontier: int, level: int, *, final: bool = False) -> None:
        if self.mode is False:
            return
        now = time.monotonic()
        elapsed = now - self.start
        if self.mode is None and elapsed < _PROGRESS_AFTER:
            return
        if not final and now - self.last < _PROGRESS_EVERY and self.printed:
            return
        if final and not self.printed:
            return
        self.last = now
        self.printed = True
        rate = states / elapsed if elapsed > 0 else 0.0
        stream = self.stream if self.stream is not None else sys.stderr
        print(f"explore: {states:,} states, {rate:,.0f} states/s, frontier {frontier:,}, "
              f"level {level}, {elapsed:.1f} s{' (done)' if final else ''}", file=stream)
