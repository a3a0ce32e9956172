"""Depth-first search for a violation: a dead marking, a place over its bound, a bad marking.

Breadth-first search gives shortest witnesses but must store every marking of every level
before it reaches the next one, so a violation a thousand steps deep in a state space of
billions is out of its reach.  A depth-first search follows one path as far as it goes and
only backtracks where a path closes on a visited marking: it finds such a violation after
storing little more than the path, as spin does (G. J. Holzmann, *The SPIN Model Checker*,
2003, chapter 8).  Its witness is the path on the stack, which need not be shortest.

Markings use the representations of the other searches: a Python int bitset when the net
is ordinary and its initial marking 1-safe (a step that would put a second token on a
place is then a 1-safety violation, or restarts the search on token counts), a tuple of
token counts otherwise.  The transitions a marking enables are recomputed only for those
whose pre-set or read arcs touch a place the last firing changed.

For deadlocks the search may follow a *stubborn set* per marking (``reduced=True``, the
sets of :mod:`petriflow.check._stubborn`): Valmari's theorem ("Stubborn sets for reduced
state space generation", 1990) preserves every dead marking whatever order the reduced
graph is searched in, so no cycle proviso is needed.  Other properties look at markings
a reduction may skip, so they are searched in full.

A search is resumable: :meth:`DepthFirst.run` works until a deadline and returns, so a
portfolio can give it slices of its budget between the chunks of another search.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any

from petriflow.check._result import Trace
from petriflow.check._stubborn import _Bits as _StubbornBits
from petriflow.check._stubborn import _Counts as _StubbornCounts
from petriflow.check._stubborn import _Engine, _Unsafe
from petriflow.errors import CheckError
from petriflow.nets import Marking, Net, fire_sequence

__all__ = ["DepthFirst"]

#: Estimated bytes one visited marking costs beyond the marking itself (its set entry).
_ENTRY_BYTES = 72
#: Seeds of stubborn sets tried per marking (those with the fewest dependents).
_SEEDS = 3
#: Firings between two looks at the clock; fewer while a probe's few markings are settled
#: (along stubborn sets a marking can cost 100 us: 64 firings would overrun a 1 ms probe).
_CHECK_EVERY = 64
_CHECK_SETTLING = 4

MarkingPredicate = Callable[[Marking], bool]
GOALS = ("deadlock", "bound", "predicate")


class _Walker:
    """Incremental enabling over one representation, on top of a stubborn-set engine."""

    def __init__(self, engine: _Engine[Any]) -> None:
        self.engine = engine
        net = engine.net
        touching = engine.touching
        # Firing t changes the places of its pre- and post-set; only transitions that
        # consume or read one of them can change from enabled to disabled or back.
        affected = []
        for t in range(len(net.transitions)):
            mask = 0
            for p, _ in (*net.pre[t], *net.post[t]):
                mask |= touching[p]
            affected.append(mask)
        self.affected: tuple[int, ...] = tuple(affected)

    def enabled_after(self, m: Any, before: int, t: int) -> int:
        """The transitions ``m`` enables, knowing that ``before`` were enabled one firing of
        ``t`` earlier."""
        changed = self.affected[t]
        now: int = self.engine.enabled_among(m, changed)
        return (before & ~changed) | now


class DepthFirst:
    """One depth-first search of one net, run in slices until it decides or is stopped.

    Parameters
    ----------
    net : Net
        Any place/transition net.
    goal : str
        ``"deadlock"``: a dead marking that ``terminal`` does not accept; ``"bound"``: a
        marking with more than ``k`` tokens on a place; ``"predicate"``: a marking that
        ``predicate`` rejects.
    reduced : bool
        Follow stubborn sets (deadlocks only).
    max_states, max_memory : int, optional
        Visited markings and estimated bytes the search may hold; past either it stops
        (``reason`` says which).
    """

    def __init__(
        self,
        net: Net,
        goal: str,
        *,
        terminal: MarkingPredicate | None = None,
        k: int = 1,
        predicate: MarkingPredicate | None = None,
        reduced: bool = False,
        max_states: int | None = None,
        max_memory: int | None = None,
    ) -> None:
        if goal not in GOALS:
            raise CheckError(f"depth-first search goal {goal!r} is unknown; choose from: "
                             f"{', '.join(GOALS)}")
        if reduced and goal != "deadlock":
            raise CheckError(f"stubborn sets preserve dead markings only; goal {goal!r} needs "
                             f"reduced=False")
        if goal == "predicate" and predicate is None:
            raise CheckError("goal 'predicate' needs a predicate over markings")
        self.net = net
        self.goal = goal
        self.terminal = terminal
        self.k = k
        self.predicate = predicate
        self.reduced = reduced
        self.max_states = max_states
        self.max_memory = max_memory
        #: The witness, once found.
        self.trace: Trace | None = None
        #: Whether every marking the search follows was visited without a violation.
        self.complete = False
        #: Why the search stopped short of deciding (a budget), else ``None``.
        self.reason: str | None = None
        self.states = 0
        self.edges = 0
        self.seconds = 0.0
        self.peak_bytes = 0
        #: Transitions enabled and transitions followed, summed over expanded markings:
        #: how much stubborn sets reduce on this net.
        self.enabled_sum = 0
        self.followed_sum = 0
        self.max_depth = 0
        self._bits = net.is_ordinary and all(n <= 1 for n in net.initial)
        self._start()

    @property
    def decided(self) -> bool:
        """Whether the search found a witness or visited everything."""
        return self.trace is not None or self.complete

    @property
    def done(self) -> bool:
        """Whether the search has decided or stopped (on a budget)."""
        return self.decided or self.reason is not None

    @property
    def method(self) -> str:
        """``"dfs+por"`` when following stubborn sets, else ``"dfs"``."""
        return "dfs+por" if self.reduced else "dfs"

    def _start(self) -> None:
        engine: _Engine[Any] = (_StubbornBits(self.net) if self._bits
                                else _StubbornCounts(self.net))
        self._walker = _Walker(engine)
        m0 = engine.initial()
        self._visited: set[Any] = {m0}
        self._path: list[Any] = [m0]
        self._via: list[int] = []
        self._enabled: list[int] = []
        self._todo: list[int] = []
        self.states = 1
        self._bytes = engine.size(m0) + _ENTRY_BYTES
        self._check_new(m0, engine.enabled(m0))

    def _check_new(self, m: Any, en: int) -> None:
        """Judge a new marking (it enables ``en``); push it unless it is a witness."""
        engine = self._walker.engine
        marking: Marking | None = None
        if self.goal == "bound":
            over = (m != 0 and self.k == 0) if self._bits else max(m, default=0) > self.k
            if over:
                self._found(m)
                return
        elif self.goal == "predicate":
            marking = engine.marking(m)
            if self.predicate is not None and not self.predicate(marking):
                self._found(m)
                return
        if not en and self.goal == "deadlock":
            if marking is None:
                marking = engine.marking(m)
            if self.terminal is None or not self.terminal(marking):
                self._found(m)
                return
        follow = engine.stubborn(m, en, _SEEDS) if self.reduced and en else en
        self.enabled_sum += en.bit_count()
        self.followed_sum += follow.bit_count()
        self._enabled.append(en)
        self._todo.append(follow)

    def _found(self, m: Any) -> None:
        engine = self._walker.engine
        final = engine.marking(m)
        self.trace = Trace(self.net, tuple(self._via), final)

    def run(self, deadline: float | None = None, settle: tuple[int, float] | None = None,
            ) -> bool:
        """Search until it decides, a budget runs out or ``deadline`` (``time.monotonic``)
        passes; whether it is :attr:`done`.  ``settle = (states, latest)`` holds the
        deadline back until ``states`` states are visited (or ``latest`` passes): a space
        that small is settled whatever the load of the machine."""
        started = time.monotonic()
        try:
            self._run(deadline, settle)
        except _Unsafe:
            if self.goal == "bound" and self.k == 1:
                # The firing just tried would put a second token on a place.
                trace_steps = (*self._via, self._pending)
                self.trace = Trace(self.net, trace_steps, fire_sequence(self.net, trace_steps))
            else:
                self._bits = False
                spent = self.seconds + time.monotonic() - started
                self._reset_counts()
                self.seconds = spent
                return self.run(deadline, settle)
        self.seconds += time.monotonic() - started
        self.peak_bytes = max(self.peak_bytes, self._bytes)
        return self.done

    def _reset_counts(self) -> None:
        self.states = self.edges = self.enabled_sum = self.followed_sum = self.max_depth = 0
        self._start()

    def _run(self, deadline: float | None, settle: tuple[int, float] | None) -> None:
        if self.done:
            return
        walker = self._walker
        engine = walker.engine
        fire = engine.fire
        size = engine.size
        enabled_after = walker.enabled_after
        visited, path, via, todo, enabled = (self._visited, self._path, self._via,
                                             self._todo, self._enabled)
        max_states, max_memory = self.max_states, self.max_memory
        every = _CHECK_EVERY if settle is None else _CHECK_SETTLING
        budget_check = every
        while todo:
            mask = todo[-1]
            if not mask:
                todo.pop()
                enabled.pop()
                path.pop()
                if via:
                    via.pop()
                continue
            low = mask & -mask
            todo[-1] = mask ^ low
            t = low.bit_length() - 1
            self._pending = t
            m2 = fire(path[-1], t)
            self.edges += 1
            if m2 in visited:
                continue
            visited.add(m2)
            self.states += 1
            self._bytes += size(m2) + _ENTRY_BYTES
            via.append(t)
            en = enabled_after(m2, enabled[-1], t)
            path.append(m2)
            if len(via) > self.max_depth:
                self.max_depth = len(via)
            self._check_new(m2, en)
            if self.trace is not None:
                return
            budget_check -= 1
            if budget_check <= 0:
                budget_check = every
                if max_states is not None and self.states >= max_states:
                    self.reason = f"max_states={max_states} reached"
                    return
                if max_memory is not None and self._bytes > max_memory:
                    self.reason = f"max_memory={max_memory} bytes reached"
                    return
                if deadline is not None and (now := time.monotonic()) > deadline and (
                        settle is None or self.states >= settle[0] or now > settle[1]):
                    return
        self.complete = True
        del self._visited
        self._visited = set()
        self._bytes = sys.getsizeof(self._visited)
