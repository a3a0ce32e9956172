"""Partial-order reduction: a breadth-first search over stubborn-set reduced state spaces.

The reduction follows A. Valmari, "Stubborn sets for reduced state space generation"
(Advances in Petri Nets 1990, LNCS 483) in the formulation for place/transition nets of
K. Schmidt, "Stubborn sets for standard properties" (ICATPN 1999) that LoLA implements.
In a marking ``m`` that enables something, a set ``S`` of transitions is *stubborn* when

- it contains an enabled transition (the seed);
- **(D1)** for every *enabled* ``t`` in ``S``, ``S`` contains every transition that can
  disable ``t`` or that ``t`` can disable;
- **(D2)** for every *disabled* ``t`` in ``S``, ``S`` contains every producer of one place
  ``p`` that holds too few tokens for ``t`` (the *scapegoat*): nothing outside ``S`` can
  then put tokens on ``p``, so ``t`` stays disabled while only transitions outside ``S``
  fire.

Only the enabled members of ``S`` are fired.  By (D1) each of them is a *key* transition
(no sequence outside ``S`` disables it) and commutes with every such sequence, so every
dead marking reachable in the full state space is reachable in the reduced one (Valmari's
theorem); reduced markings are full markings, so a dead marking found is a real one.

**Read arcs.**  Markings only change through consuming and producing arcs, and tokens
only disappear through consuming ones; a reader needs its tokens but leaves them.  So a
transition ``u`` can disable ``t`` exactly when ``u`` consumes from a place ``t`` consumes
or reads, and ``t`` can disable ``u`` exactly when ``t`` consumes from a place ``u``
consumes or reads.  Two transitions that only read a common place are independent: both
orders give the same marking and neither can take the other's tokens.  (D1) therefore
adds, for an enabled ``t``, the consumers of ``pre(t) ∪ read(t)`` and the readers of
``pre(t)``.  A disabled ``t`` may lack tokens on a read place as well as on a consumed
one; either can be its scapegoat, and (D2) adds that place's producers.

**Choices** (cheap heuristics as in LoLA): every enabled transition is tried as the seed
and the set with the fewest enabled members wins, a closure being abandoned as soon as it
is no better than the best one so far; a scapegoat is the insufficient place whose
producers add the fewest transitions not already in the set.

**The proviso.**  ``proviso=True`` adds the cycle (ignoring) proviso in a breadth-first
form: a marking ``v`` one of whose reduced successors was already visited at a depth no
greater than ``v``'s is expanded in full.  Depths cannot rise all the way round a cycle, so
every cycle of the reduced graph has such an edge, and the marking it leaves was visited
after the one it enters (breadth-first search discovers every marking of depth ``d``
before it expands one): every cycle has a fully expanded marking, and no enabled
transition is postponed forever.  Diamonds (a successor found one level deeper by a
sibling) close no cycle and do not count.  Besides dead
markings this preserves *fireability*: every transition enabled in some reachable marking
is enabled in some marking of the reduced graph (the postponed key transitions never
disable it, by (D1)), so the set ``details["enabled"]`` of transitions seen enabled
decides dead transitions once the search is complete (pass ``terminal=lambda m: True`` so
that no dead marking stops it).  Among the stubborn sets grown from each seed, the
smallest without such a closing successor is fired.  It does **not** preserve
reachability of a given marking or 1-safety (the key transitions fired in addition can
consume the tokens such a property looks at); those need the full search.

Nets that are ordinary and whose initial marking is 1-safe are searched with bitset
markings (Python ints); a step that would put a second token on a place restarts the
search with token counts, which also serve nets with arc weights.  Traces are shortest
within the reduced graph, which need not be shortest overall (``details["shortest"]``).
"""

from __future__ import annotations

import abc
import math
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Generic, TypeVar

import numpy as np
import numpy.typing as npt

from petriflow.check._bounds import UNBOUNDED, may_grow_without_bound
from petriflow.check._result import Result, Stats, Trace, Verdict
from petriflow.errors import CheckError
from petriflow.nets import Marking, Net

__all__ = ["find_deadlock_por"]

#: Estimated bytes one visited marking costs beyond the marking itself: its entry in the
#: visited dictionary and in the parent and via lists.
_ENTRY_BYTES = 120

Terminal = Callable[[Marking], bool]
S = TypeVar("S", int, tuple[int, ...])


class _Unsafe(Exception):
    """Raised inside the bitset engine when a firing would put a second token on a place."""


def _bits_of(mask: int) -> Iterator[int]:
    while mask:
        low = mask & -mask
        yield low.bit_length() - 1
        mask ^= low


def _mask(indices: Iterable[int]) -> int:
    mask = 0
    for i in indices:
        mask |= 1 << i
    return mask


class _Engine(abc.ABC, Generic[S]):
    """What the search needs of a marking representation ``S``, precomputed per net."""

    def __init__(self, net: Net) -> None:
        n_t = len(net.transitions)
        consumers = tuple(map(_mask, net.consumers))
        touching = tuple(c | _mask(r) for c, r in zip(consumers, net.readers, strict=True))
        dependent = []
        for t in range(n_t):
            mask = 0
            for p, _ in net.pre[t]:
                mask |= touching[p]
            for p, _ in net.read[t]:
                mask |= consumers[p]
            dependent.append(mask & ~(1 << t))
        self.net = net
        #: Per transition: what (D1) adds when it is enabled.
        self.dependent: tuple[int, ...] = tuple(dependent)
        #: Per place: its producers, what (D2) adds when it is the scapegoat.
        self.producers: tuple[int, ...] = tuple(map(_mask, net.producers))
        #: Per transition, its key when ordered by how many dependents, then by index.
        self.rank: tuple[int, ...] = tuple(d.bit_count() * n_t + t
                                           for t, d in enumerate(dependent))
        #: Per place: the transitions that consume or read it.
        self.touching: tuple[int, ...] = touching

    @abc.abstractmethod
    def initial(self) -> S:
        """The initial marking."""

    @abc.abstractmethod
    def enabled(self, m: S) -> int:
        """The transitions ``m`` enables, as a bitmask over transition indices."""

    @abc.abstractmethod
    def enabled_among(self, m: S, candidates: int) -> int:
        """Which of ``candidates`` (a bitmask over transitions) ``m`` enables."""

    @abc.abstractmethod
    def fire(self, m: S, t: int) -> S:
        """The marking after ``t`` fires in ``m`` (``t`` is enabled)."""

    @abc.abstractmethod
    def short_mask(self, m: S, t: int) -> int:
        """The places that hold too few tokens for ``t`` in ``m``, as a bitmask."""

    @abc.abstractmethod
    def marking(self, m: S) -> Marking:
        """``m`` as a :class:`Marking`."""

    @abc.abstractmethod
    def size(self, m: S) -> int:
        """Estimated bytes ``m`` takes."""

    def closure(self, m: S, enabled: int, seed: int, limit: float) -> int | None:
        """The enabled members of the stubborn set grown from ``seed``.

        Grown a layer at a time: each enabled member adds its dependents (D1), each
        disabled one the producers of a scapegoat place (D2), the scapegoat whose producers
        add the fewest enabled members, then the fewest in all (the set is judged by its
        enabled members).  ``None`` as soon as it has ``limit`` enabled members or more (no
        better than a set already found); with ``limit=2``, whether ``seed`` is alone in
        its set (what :mod:`~petriflow.check._reduce` asks).
        """
        dependent, producers, short = self.dependent, self.producers, self.short_mask
        # A scapegoat's key as one int, (fewest enabled, then fewest in all) in that order.
        weight = len(dependent) + 1
        members, count, layer = 1 << seed, 1, 1 << seed
        while layer:
            add = 0
            # Bits are taken off by hand: a generator per layer costs more than the layer.
            rest = layer & enabled
            while rest:
                low = rest & -rest
                rest ^= low
                add |= dependent[low.bit_length() - 1]
            rest = layer & ~enabled
            while rest:
                low = rest & -rest
                rest ^= low
                places = short(m, low.bit_length() - 1)
                if not places & (places - 1):  # one short place: the scapegoat
                    add |= producers[places.bit_length() - 1]
                    continue
                # the first of the places whose producers add the fewest, as min() picks
                low = places & -places
                places ^= low
                best = producers[low.bit_length() - 1] & ~members
                best_key = (best & enabled).bit_count() * weight + best.bit_count()
                while places:
                    low = places & -places
                    places ^= low
                    a = producers[low.bit_length() - 1] & ~members
                    key = (a & enabled).bit_count() * weight + a.bit_count()
                    if key < best_key:
                        best, best_key = a, key
                add |= best
            add &= ~members
            count += (add & enabled).bit_count()
            if count >= limit:
                return None
            members |= add
            layer = add
        return members & enabled

    def stubborn(self, m: S, enabled: int, tries: int | None = None) -> int:
        """The enabled members of a small stubborn set of ``m`` (``enabled`` is not 0).

        Every enabled transition is tried as the seed, in index order; with ``tries``, only
        that many, those with the fewest dependents first (a closure can cost hundreds of
        steps, as where a transition reads a place that the last of a long chain
        consumes).
        """
        best, best_count = enabled, enabled.bit_count()
        if best_count == 1:
            return best
        seeds = (_bits_of(enabled) if tries is None
                 else sorted(_bits_of(enabled), key=self.rank.__getitem__)[:tries])
        for seed in seeds:
            if best_count == 1:
                break
            found = self.closure(m, enabled, seed, best_count)
            if found is not None:
                best, best_count = found, found.bit_count()
        return best

    def stubborn_sets(self, m: S, enabled: int) -> list[int]:
        """The enabled members of the stubborn sets grown from each seed, smallest first."""
        found = {self.closure(m, enabled, seed, math.inf) for seed in _bits_of(enabled)}
        return sorted((s for s in found if s is not None), key=int.bit_count)


class _Bits(_Engine[int]):
    """1-safe markings as bitsets: bit ``p`` set when place ``p`` holds its token."""

    def __init__(self, net: Net) -> None:
        super().__init__(net)
        self.need = net.need_bits
        self.pre = net.pre_bits
        self.post = net.post_bits

    def initial(self) -> int:
        return sum(1 << p for p, n in enumerate(self.net.initial) if n)

    def enabled(self, m: int) -> int:
        mask = 0
        for t, need in enumerate(self.need):
            if m & need == need:
                mask |= 1 << t
        return mask

    def enabled_among(self, m: int, candidates: int) -> int:
        need = self.need
        mask = 0
        while candidates:  # by hand, as in closure()
            low = candidates & -candidates
            candidates ^= low
            wanted = need[low.bit_length() - 1]
            if m & wanted == wanted:
                mask |= low
        return mask

    def fire(self, m: int, t: int) -> int:
        kept = m & ~self.pre[t]
        if kept & self.post[t]:
            raise _Unsafe
        return kept | self.post[t]

    def short_mask(self, m: int, t: int) -> int:
        return self.need[t] & ~m

    def marking(self, m: int) -> Marking:
        return Marking((m >> p) & 1 for p in range(len(self.net.places)))

    def size(self, m: int) -> int:
        return sys.getsizeof(m)


def _nonzero_rows(matrix: npt.NDArray[np.int64]) -> tuple[tuple[tuple[int, int], ...], ...]:
    """Per row of ``matrix``, its ``(column, entry)`` pairs that are not 0, by column."""
    rows, columns = np.nonzero(matrix)
    out: list[list[tuple[int, int]]] = [[] for _ in range(matrix.shape[0])]
    for r, c, v in zip(rows.tolist(), columns.tolist(), matrix[rows, columns].tolist(),
                       strict=True):
        out[r].append((c, v))
    return tuple(map(tuple, out))


class _Counts(_Engine[tuple[int, ...]]):
    """Markings as token counts, for nets with arc weights or more than one token a place."""

    def __init__(self, net: Net) -> None:
        super().__init__(net)
        self.need = _nonzero_rows(net.need_matrix)
        self.delta = _nonzero_rows(net.incidence.T)

    def initial(self) -> tuple[int, ...]:
        return tuple(self.net.initial)

    def enabled(self, m: tuple[int, ...]) -> int:
        mask = 0
        for t, need in enumerate(self.need):
            if all(m[p] >= w for p, w in need):
                mask |= 1 << t
        return mask

    def enabled_among(self, m: tuple[int, ...], candidates: int) -> int:
        need = self.need
        mask = 0
        while candidates:  # by hand, as in closure()
            low = candidates & -candidates
            candidates ^= low
            for p, w in need[low.bit_length() - 1]:
                if m[p] < w:
                    break
            else:
                mask |= low
        return mask

    def fire(self, m: tuple[int, ...], t: int) -> tuple[int, ...]:
        counts = list(m)
        for p, d in self.delta[t]:
            counts[p] += d
        return tuple(counts)

    def short_mask(self, m: tuple[int, ...], t: int) -> int:
        mask = 0
        for p, w in self.need[t]:
            if m[p] < w:
                mask |= 1 << p
        return mask

    def marking(self, m: tuple[int, ...]) -> Marking:
        return Marking(m)

    def size(self, m: tuple[int, ...]) -> int:
        return sys.getsizeof(m)


def _check_budget(name: str, value: object, integral: bool) -> None:
    kinds = (int,) if integral else (int, float)
    if value is None or (isinstance(value, kinds) and not isinstance(value, bool) and value > 0):
        return
    what = "an int" if integral else "a number"
    raise CheckError(f"{name} must be {what} > 0 or None, not {value!r}")


def _without_closing(
    engine: _Engine[S], m: S, enabled: int, index: dict[S, int], depth: list[int], level: int
) -> int:
    """The smallest stubborn set none of whose successors was visited at ``level`` or less.

    When every stubborn set has such a successor, all of ``enabled`` (the proviso).
    """
    closing: dict[int, bool] = {}

    def closes(t: int) -> bool:
        if t not in closing:
            known = index.get(engine.fire(m, t))
            closing[t] = known is not None and depth[known] <= level
        return closing[t]

    return next((c for c in engine.stubborn_sets(m, enabled)
                 if not any(closes(t) for t in _bits_of(c))), enabled)


def _covers_an_ancestor(m: S, i: int, states: list[S], parent: list[int]) -> bool:
    """Whether counts ``m``, new (so differing from each), cover state ``i`` or one of its
    ancestors."""
    while i >= 0:
        if all(a >= b for a, b in zip(m, states[i], strict=True)):  # type: ignore[call-overload]
            return True
        i = parent[i]
    return False


def _search(
    engine: _Engine[S],
    terminal: Terminal | None,
    max_states: int | None,
    timeout: float | None,
    max_memory: int | None,
    proviso: bool,
    started: float,
    tick: Callable[[int], None] | None = None,
    cover: bool = False,
) -> Result:
    """The reduced breadth-first search; ``cover`` adds the covering test that a net no
    invariant bounds needs for the search to end: by Dickson's lemma every infinite path of
    the search tree has a marking strictly covering an ancestor."""
    net = engine.net
    deadline = None if timeout is None else started + timeout
    start = engine.initial()
    index: dict[S, int] = {start: 0}
    states: list[S] = [start]
    parent: list[int] = [-1]
    via: list[int] = [-1]
    depth: list[int] = [0]
    edges = 0
    full = 0
    seen_enabled = 0
    peak = engine.size(start) + _ENTRY_BYTES

    def stats() -> Stats:
        return Stats(len(states), edges, time.monotonic() - started, peak, "explicit+por")

    def details() -> dict[str, object]:
        names = tuple(net.transitions[t].name for t in _bits_of(seen_enabled))
        return {"proviso": proviso, "fully_expanded": full, "enabled": names,
                "shortest": False}

    def inconclusive(reason: str) -> Result:
        # Worded as the explorer words its budgets, so answers read alike.
        reached = f"{reason} after {len(states)} states, {edges} edges (reduced)"
        return Result("deadlock", Verdict.INCONCLUSIVE, stats(), reason=reached,
                      details=details())

    head = 0
    while head < len(states):
        m = states[head]
        if head & 255 == 0:
            if deadline is not None and time.monotonic() > deadline:
                return inconclusive(f"timeout={timeout:g} s reached")
            if tick is not None:
                tick(len(states))
        enabled = engine.enabled(m)
        seen_enabled |= enabled
        if not enabled:
            marking = engine.marking(m)
            if terminal is None or not terminal(marking):
                path = []
                i = head
                while parent[i] >= 0:
                    path.append(via[i])
                    i = parent[i]
                trace = Trace(net, tuple(reversed(path)), marking)
                return Result("deadlock", Verdict.VIOLATED, stats(), trace=trace,
                              details=details())
            head += 1
            continue
        if proviso:
            chosen = _without_closing(engine, m, enabled, index, depth, depth[head])
            full += chosen == enabled
        else:
            chosen = engine.stubborn(m, enabled)
        for t in _bits_of(chosen):
            successor = engine.fire(m, t)
            edges += 1
            if successor in index:
                continue
            if max_states is not None and len(states) >= max_states:
                return inconclusive(f"max_states={max_states} reached")
            if cover and _covers_an_ancestor(successor, head, states, parent):
                return inconclusive(UNBOUNDED)
            index[successor] = len(states)
            states.append(successor)
            parent.append(head)
            via.append(t)
            depth.append(depth[head] + 1)
            peak += engine.size(successor) + _ENTRY_BYTES
            if max_memory is not None and peak > max_memory:
                return inconclusive(f"max_memory={max_memory} bytes reached")
        head += 1
    return Result("deadlock", Verdict.HOLDS, stats(), details=details())


def find_deadlock_por(
    net: Net,
    *,
    terminal: Terminal | None = None,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    proviso: bool = False,
    tick: Callable[[int], None] | None = None,
) -> Result:
    """Search for a reachable deadlock over the stubborn-set reduced state space.

    A deadlock is a reachable marking that enables no transition and is not ``terminal``
    (a predicate over markings; ``None``: no marking is terminal).  The answer is the
    same as a full search's; the trace is shortest within the reduced graph.

    Parameters
    ----------
    net : Net
        Any place/transition net; bitset markings when it is ordinary and 1-safe.
    terminal : callable, optional
        ``terminal(marking) -> bool``: dead markings it accepts are not deadlocks.
    max_states, timeout, max_memory : optional
        Budgets (visited markings, seconds, estimated bytes); when one runs out the answer
        is inconclusive and ``reason`` says which.
    proviso : bool
        Add the cycle proviso, which also preserves fireability of every transition
        (``details["enabled"]``); see the module docstring.
    tick : callable, optional
        Called with the markings visited so far, every few hundred of them: a portfolio
        runs its other methods there and stops this search by raising.

    Returns
    -------
    Result
        Property ``"deadlock"``, method ``"explicit+por"``.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["r"], "b": ["s"]},
    ...                     initial={"p": 1, "q": 1})
    >>> result = find_deadlock_por(net)
    >>> result.verdict, result.trace.names, result.stats.states
    (Verdict.VIOLATED, ('a', 'b'), 3)
    """
    _check_budget("max_states", max_states, True)
    _check_budget("timeout", timeout, False)
    _check_budget("max_memory", max_memory, True)
    if terminal is not None and not callable(terminal):
        raise CheckError(f"terminal must be a predicate over markings or None, not {terminal!r}")
    started = time.monotonic()
    safe_start = all(n <= 1 for n in net.initial)
    if net.is_ordinary and safe_start:
        try:
            return _search(_Bits(net), terminal, max_states, timeout, max_memory, proviso,
                           started, tick)
        except _Unsafe:
            pass
    return _search(_Counts(net), terminal, max_states, timeout, max_memory, proviso, started,
                   tick, cover=may_grow_without_bound(net))
