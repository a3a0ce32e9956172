"""Symbolic reachability of 1-safe nets: every reachable marking at once, as a BDD.

An explicit search stores markings one by one; where a net's parts run side by side its
markings are the product of theirs, and a fork-join graph of width 12 has billions.  A
binary decision diagram stores such a set by its structure, at the size of the sum (Burch,
Clarke, McMillan et al., "Symbolic model checking: 10^20 states and beyond", 1990; for
Petri nets, Pastor, Cortadella and Roig, "Symbolic analysis of bounded Petri nets", IEEE
Transactions on Computers 50(5), 2001).  The diagrams are CUDD's (Somenzi), through the
``dd`` package.

**Encoding.**  One boolean variable per place, true when it holds a token: exact as long
as no place holds two.  So the search fires a transition only where that stays true, and
a firing that would put a second token on a place is a **violation** of 1-safety, found
with the marking it starts from: what the search covers is exactly the markings reached
by 1-safe firings, and any marking with two tokens on a place is one firing beyond them.
A transition that needs two tokens on a place (an arc weight) is never enabled in a
1-safe marking.

**Search.**  Chaining (see :class:`SymbolicSearch`), with the transitions in causal
order (:func:`_causal_depths`) and each image one pass of CUDD (AndAbstract).  Its
witnesses are rebuilt backwards through the sets each image added; they fire on the net
but need not be shortest.  The variables are ordered by the FORCE heuristic (Aloul,
Markov, Sakallah, GLSVLSI 2003), which puts the places of a transition close together;
CUDD's dynamic reordering is off, since sifting cost more than it saved on the nets
tried (compiled robot graphs, fork-join pipelines).

**Beyond the markings.**  A complete search also tells which transitions some reachable
marking enables (the others never fire), and, going backwards from the initial marking
within the markings found, whether it can always be reached again (reversibility).

**Counts.**  :attr:`SymbolicSpace.states` is exact (an integer traversal of the diagram,
not CUDD's floating-point count), so it can be compared with an explicit search's.

Answers stay exact: a complete search without a violation proves 1-safety and gives the
exact number of reachable markings; a witness always fires on the net; a search stopped
by its budget says so and proves nothing.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Generator, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from petriflow.check._result import Trace
from petriflow.errors import CheckError
from petriflow.nets import Marking, Net, fire_sequence

if TYPE_CHECKING:
    from dd.cudd import BDD, Function
else:
    BDD = Function = Any

__all__ = ["SymbolicSearch", "SymbolicSpace", "available", "symbolic_explore"]

#: Rounds of the FORCE ordering heuristic.
_FORCE_ROUNDS = 40
#: CUDD's memory when the caller gives no ``max_memory`` (it grows its tables up to it),
#: and the least it is given: a search allowed less does not start.
_DEFAULT_MEMORY = 2 << 30
LEAST_MEMORY = 64 << 20


def available() -> bool:
    """Whether CUDD (the ``dd`` package's ``dd.cudd``) can be imported here."""
    try:
        import dd.cudd  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass(frozen=True, slots=True)
class SymbolicSpace:
    """What a symbolic search of ``net`` found.

    ``states`` is the exact number of distinct markings found, ``rounds`` the rounds of
    chaining run and ``nodes`` the size of the diagram of all of them.  ``unsafe`` is a
    firing sequence that puts a second token on a place (its last firing does),
    ``deadlock`` one to a dead marking (found in the rounds run: with
    ``stop_at_deadlock`` in the first round that met one); neither need be shortest.
    ``complete`` means every reachable marking was found (then the net is 1-safe); a
    search that met a violation stops there, since the encoding holds one token a place.
    ``fireable`` (when asked for) holds the transitions some marking found enables.
    """

    net: Net
    complete: bool
    states: int
    rounds: int
    nodes: int
    seconds: float
    unsafe: Trace | None
    deadlock: Trace | None
    reason: str | None = None
    #: The transitions some found marking enables (indices), when asked for: on a
    #: complete search, the others can never fire.
    fireable: frozenset[int] | None = None
    #: When asked for, on a complete search: whether the initial marking can be reached
    #: again from every marking (reversibility), and if not a firing sequence to a
    #: marking from which it cannot.
    home: bool | None = None
    away: Trace | None = None

    @property
    def safe(self) -> bool | None:
        """``True`` proved, ``False`` with a witness, ``None`` undecided."""
        if self.unsafe is not None:
            return False
        return True if self.complete else None


@dataclass(frozen=True, slots=True)
class _Step:
    """One transition as BDDs: enabled and 1-safe (``go``), enabled but putting a second
    token on a place (``bad``), the places it changes and their values after."""

    index: int
    go: Function
    bad: Function
    changed: tuple[str, ...]
    after: Function


def _force_order(net: Net) -> list[int]:
    """Places in the order that keeps each transition's places close (FORCE)."""
    n = len(net.places)
    edges = [sorted({p for table in (net.pre, net.post, net.read) for p, _ in table[t]})
             for t in range(len(net.transitions))]
    edges = [e for e in edges if len(e) > 1]
    position = list(range(n))
    best: tuple[int, list[int]] | None = None
    for _ in range(_FORCE_ROUNDS):
        total = [0.0] * n
        count = [0] * n
        for e in edges:
            centre = sum(position[p] for p in e) / len(e)
            for p in e:
                total[p] += centre
                count[p] += 1
        pull = [total[p] / count[p] if count[p] else float(position[p]) for p in range(n)]
        order = sorted(range(n), key=lambda p: (pull[p], p))
        for i, p in enumerate(order):
            position[p] = i
        span = sum(max(position[p] for p in e) - min(position[p] for p in e) for e in edges)
        if best is None or span < best[0]:
            best = (span, order)
    return best[1] if best is not None else []


def _causal_depths(net: Net) -> list[float]:
    """Per transition, how many firings deep it can first fire, judged structurally: a
    place marked initially is at depth 0, a transition as deep as its deepest input
    place, its output places one deeper (the least over their producers).  Chaining
    applies the transitions in this order, so that one round carries tokens down a
    whole pipeline: 10 rounds instead of 33 on PATSY's net reduced for deadlocks, and
    half the time."""
    never = float("inf")
    place = [0.0 if k else never for k in net.initial]
    depth = [never] * len(net.transitions)
    changed = True
    while changed:
        changed = False
        for t in range(len(net.transitions)):
            d = max((place[p] for table in (net.pre, net.read) for p, _ in table[t]),
                    default=0.0)
            if d < depth[t]:
                depth[t] = d
                changed = True
            for p, _ in net.post[t]:
                if d + 1 < place[p]:
                    place[p] = d + 1
                    changed = True
    return depth


class _Encoding:
    """The net's places as BDD variables, its transitions as :class:`_Step` s."""

    def __init__(self, net: Net, max_memory: int | None) -> None:
        import dd.cudd

        self.net = net
        memory = _DEFAULT_MEMORY if max_memory is None else max(LEAST_MEMORY, max_memory)
        try:
            self.bdd: BDD = dd.cudd.BDD(memory_estimate=memory)
        except ValueError:  # more than the machine has: CUDD's own default
            self.bdd = dd.cudd.BDD()
        self.bdd.configure(reordering=False)
        self.and_exists = dd.cudd.and_exists
        self.names = [f"p{i}" for i in range(len(net.places))]
        order = _force_order(net)
        self.bdd.declare(*(self.names[p] for p in order))
        self.x = [self.bdd.var(name) for name in self.names]
        depth = _causal_depths(net)
        self.steps = sorted((s for t in range(len(net.transitions)) if (s := self._step(t))),
                            key=lambda s: (depth[s.index], s.index))
        self.enabled = self.bdd.false
        for s in self.steps:
            self.enabled |= s.go | s.bad

    def close(self) -> None:
        """Drop every diagram before the manager (CUDD insists on that order)."""
        self.steps.clear()
        self.x.clear()
        del self.enabled
        del self.bdd

    def cube(self, values: dict[int, int]) -> Function:
        u = self.bdd.true
        for p, v in values.items():
            u &= self.x[p] if v else ~self.x[p]
        return u

    def _step(self, t: int) -> _Step | None:
        net, b = self.net, self.bdd
        pre, post, read = dict(net.pre[t]), dict(net.post[t]), dict(net.read[t])
        need = {p: max(pre.get(p, 0), read.get(p, 0)) for p in pre.keys() | read.keys()}
        if any(w > 1 for w in need.values()):
            return None  # never enabled in a 1-safe marking
        enabled = self.cube(dict.fromkeys(need, 1))
        surely = False
        overflow = b.false
        after: dict[int, int] = {}
        for p in sorted(pre.keys() | post.keys()):
            taken, given = pre.get(p, 0), post.get(p, 0)
            if taken == given:
                continue
            if given > 1:
                surely = True
            elif not taken:
                overflow |= self.x[p]  # a second token if it has one already
            after[p] = min(given, 1)
        bad = enabled if surely else enabled & overflow
        return _Step(t, enabled & ~bad, bad, tuple(self.names[p] for p in after),
                     self.cube(after))

    def image(self, s: _Step, states: Function) -> Function:
        if not s.changed:
            return states & s.go
        # one pass of CUDD for the conjunction and the quantification (AndAbstract)
        return self.and_exists(states, s.go, s.changed) & s.after

    def preimage(self, s: _Step, states: Function) -> Function:
        if not s.changed:
            return states & s.go
        return self.and_exists(states, s.after, s.changed) & s.go

    def marking(self, u: Function) -> Function:
        """One marking of the set ``u`` (not empty), as a cube."""
        assignment = self.bdd.pick(u, care_vars=set(self.names))
        if assignment is None:
            raise AssertionError("picked a marking from an empty set")
        return self.cube({i: int(assignment[n]) for i, n in enumerate(self.names)})

    def count(self, u: Function) -> int:
        """The exact number of markings in ``u`` (over every place's variable)."""
        n = len(self.names)
        memo: dict[int, int] = {}

        def over(f: Function, level: int) -> int:
            # assignments to the variables at levels level.. n-1 that satisfy f
            if f == self.bdd.true:
                return 1 << (n - level)
            if f == self.bdd.false:
                return 0
            top = int(f.level)
            regular = ~f if f.negated else f
            key = int(regular)
            below: int | None = memo.get(key)
            if below is None:
                below = over(regular.low, top + 1) + over(regular.high, top + 1)
                memo[key] = below
            if f.negated:
                below = (1 << (n - top)) - below
            return below << (top - level)

        return over(u, 0)


def _initial(enc: _Encoding) -> Function:
    return enc.cube({p: min(k, 1) for p, k in enumerate(enc.net.initial)})


_MISSING = "the symbolic search needs the dd package with CUDD (dd.cudd): pip install dd"
#: The dead markings a search sorts into terminal and not (``allowed``) at most.
_MOST_DEAD = 4096


def _back(enc: _Encoding, added: Sequence[tuple[int, Function]], end: Function,
          last: int) -> tuple[list[int], Function]:
    """A firing sequence from a marking of ``added[0]`` to a marking of ``end``, a subset
    of ``added[last]``, and that first marking.  ``added`` lists the markings each image
    added, in order, with the step that added them: each marking of an entry after the
    first has a predecessor in an earlier one, so going back always ends in the first."""
    here = enc.marking(end)
    path: list[int] = []
    j = last
    while j > 0:
        step, _ = added[j]
        before = enc.preimage(enc.steps[step], here)
        j = next(k for k in range(j) if before & added[k][1] != enc.bdd.false)
        path.append(enc.steps[step].index)
        here = enc.marking(before & added[j][1])
    path.reverse()
    return path, here


def _trace(enc: _Encoding, rings: Sequence[Function], end: Function) -> tuple[int, ...]:
    """A firing sequence from the initial marking to a marking of ``end``.

    ``rings[0]`` is the initial marking and ``rings[r]`` the markings round ``r`` added
    (the last may be a round still under way); ``end`` meets one of them.  Going back
    round by round, each round is run again from the one before, this time keeping the
    markings each image adds (a search keeps only its rounds: keeping every image cost
    a quarter of the search's time), and :func:`_back` walks back through them."""
    b = enc.bdd
    r = next(r for r, ring in enumerate(rings) if end & ring != b.false)
    here = enc.marking(end & rings[r])
    path: list[int] = []
    while r > 0:
        reached = b.false
        for ring in rings[:r]:
            reached |= ring
        source = rings[r - 1]
        added = [(-1, source)]
        for i, s in enumerate(enc.steps):  # the round again, as far as ``here``
            image = enc.image(s, source) & ~reached
            if image != b.false:
                reached |= image
                source |= image
                added.append((i, image))
                if image & here != b.false:
                    break
        part, here = _back(enc, added, here, len(added) - 1)
        path[:0] = part
        r -= 1
    return tuple(path)


def _backward(enc: _Encoding, reached: Function,
              target: Function) -> Generator[None, None, Function]:
    """The markings of ``reached`` from which a marking of ``target`` can be reached:
    chaining backwards through the preimages, each step in turn, until a round adds
    nothing (yielding after each preimage, so that a search can pause there)."""
    b = enc.bdd
    back = frontier = target & reached
    while frontier != b.false:
        new = b.false
        source = frontier
        for s in reversed(enc.steps):
            before = enc.preimage(s, source) & reached & ~back
            if before != b.false:
                back |= before
                new |= before
                source |= before
            yield
        frontier = new
    return back


def _witness(net: Net, transitions: tuple[int, ...]) -> Trace:
    return Trace(net, transitions, Marking(fire_sequence(net, transitions)))


class SymbolicSearch:
    """A symbolic search that can be paused and resumed (:meth:`run`), so that a
    portfolio can give it slices of its time; :func:`symbolic_explore` runs one through.

    The search is *chaining*: each round applies the transitions in turn, each to the
    markings new in the round before and those its earlier transitions added (Roig,
    Cortadella and Pastor, "Verification of asynchronous circuits by BDD-based model
    checking of Petri nets", 1995), until a round adds nothing.  Far fewer rounds than a
    breadth-first search has levels (2 against 118 on a fork-join of width 8), so the
    witnesses it rebuilds need not be shortest.

    ``max_states`` is looked at after each round (the count is exact, and costs a walk
    over the diagram): past it the search stops.  ``allowed``, given, sorts dead markings
    (rows of counts) into allowed (``True``: terminal) and not; a dead marking counts as a
    deadlock only when not allowed.  Then at most ``_MOST_DEAD`` dead markings are
    sorted; beyond that the deadlock question is left open (:attr:`SymbolicSpace.reason`
    says so).  Without ``deadlocks`` dead markings are not looked for (a 1-safety check
    needs none).  With ``fireable`` a search that ends says which transitions some
    marking it found enables (:attr:`SymbolicSpace.fireable`).  With ``home`` a search
    that finds every marking goes on backwards from the initial marking, within them, to
    tell whether it can always be reached again (:attr:`SymbolicSpace.home`).
    """

    def __init__(self, net: Net, *, max_memory: int | None = None,
                 max_states: int | None = None,
                 allowed: Callable[[npt.NDArray[np.int64]], npt.NDArray[np.bool_]] | None
                 = None, stop_at_deadlock: bool = False, deadlocks: bool = True,
                 fireable: bool = False, home: bool = False) -> None:
        self.net = net
        self.want_fireable = fireable
        self.fireable: frozenset[int] | None = None
        self.want_home = home
        self.home: bool | None = None
        self.away: tuple[int, ...] | None = None
        self.allowed = allowed
        self.stop_at_deadlock = stop_at_deadlock
        self.deadlocks = deadlocks
        self.seconds = 0.0
        self.rounds = 0
        self.unsafe: tuple[int, ...] | None = None
        self.deadlock: tuple[int, ...] | None = None
        self.reason: str | None = None
        self.done = False
        #: dd.cudd could not be imported (known after the first :meth:`run`).
        self.missing = False
        self.sorted_dead = 0
        self._states = 1
        self._nodes = 1
        self._max_memory = max_memory
        self._max_states = max_states
        self._enc: _Encoding | None = None
        self._steps: Iterator[None] | None = None
        self._reached: Function | None = None
        if any(k > 1 for k in net.initial):
            self.unsafe = ()
            self.done = True

    def run(self, deadline: float | None) -> bool:
        """Search until ``deadline`` (``time.monotonic()``; ``None``: to the end); whether
        the search is over (complete, or stopped at a witness or on the memory)."""
        if self.done:
            return True
        if self._steps is None and not available():
            # asked here, not when made: importing dd (and networkx with it) is for the
            # checks that come this far
            self.reason = _MISSING
            self.missing = True
            self.done = True
            return True
        started = time.monotonic()
        try:
            if self._steps is None:
                self._enc = _Encoding(self.net, self._max_memory)
                self._steps = self._search(self._enc)
            for _ in self._steps:
                if deadline is not None and time.monotonic() > deadline:
                    return False
            self.done = True
        except RuntimeError as e:  # CUDD out of memory
            self.reason = f"the BDD package stopped: {e}"
            self.done = True
        finally:
            self.seconds += time.monotonic() - started
            if self.done:
                self.close()
        return True

    def close(self) -> None:
        """Free the diagrams (the counts found stay)."""
        self._refresh()
        self._steps = None
        self._reached = None
        if self._enc is not None:
            self._enc.close()
            self._enc = None

    def found_estimate(self) -> float:
        """About how many markings the search has found (CUDD's floating-point count,
        cheap: for sharing time, not for reporting)."""
        if self._enc is None or self._reached is None:
            return float(self._states)
        return float(self._enc.bdd.count(self._reached, nvars=len(self._enc.names)))

    def _refresh(self) -> None:
        if self._enc is not None and self._reached is not None:
            self._states = self._enc.count(self._reached)
            self._nodes = len(self._reached)

    def space(self, reason: str | None = None) -> SymbolicSpace:
        """What the search found so far; ``reason`` says why it stopped, if it did not
        end."""
        self._refresh()
        complete = (self.done and self.reason is None and self.unsafe is None
                    and not (self.stop_at_deadlock and self.deadlock is not None))
        return SymbolicSpace(
            self.net, complete, self._states, self.rounds, self._nodes, self.seconds,
            None if self.unsafe is None else _witness(self.net, self.unsafe),
            None if self.deadlock is None else _witness(self.net, self.deadlock),
            self.reason if self.done or complete else reason, self.fireable,
            self.home, None if self.away is None else _witness(self.net, self.away))

    def _dead(self, enc: _Encoding, stuck: Function) -> Function | None:
        """The markings of ``stuck`` (dead) that are deadlocks: all of them, or without
        the allowed ones (``None``: too many to sort)."""
        if self.allowed is None:
            return stuck
        names = enc.names
        rows: list[list[int]] = []
        for assignment in enc.bdd.pick_iter(stuck, care_vars=set(names)):
            rows.append([int(assignment[n]) for n in names])
            self.sorted_dead += 1
            if self.sorted_dead > _MOST_DEAD:
                return None
        ok = self.allowed(np.asarray(rows, dtype=np.int64))
        bad = [row for row, fine in zip(rows, ok, strict=True) if not fine]
        if not bad:
            return enc.bdd.false
        return enc.cube(dict(enumerate(bad[0])))

    def _search(self, enc: _Encoding) -> Iterator[None]:
        b = enc.bdd
        frontier = reached = self._reached = _initial(enc)
        rings = [reached]  # the initial marking, then what each round added
        dead_open = False
        while frontier != b.false:
            self.rounds += 1
            new = b.false
            source = frontier  # and what this round added so far
            for s in enc.steps:
                wrong = source & s.bad
                if wrong != b.false:
                    self.unsafe = (*_trace(enc, [*rings, new], wrong), s.index)
                    return
                image = enc.image(s, source) & ~reached
                if image != b.false:
                    reached |= image
                    new |= image
                    source |= image
                    self._reached = reached
                yield
            frontier = new
            rings.append(new)
            if self._max_states is not None and frontier != b.false:
                self._refresh()
                if self._states > self._max_states:
                    self.reason = f"max_states={self._max_states}"
                    return
            if not self.deadlocks or self.deadlock is not None or dead_open:
                continue  # no dead marking is looked for (any more)
            fresh = frontier if self.rounds > 1 else frontier | rings[0]
            stuck = fresh & ~enc.enabled
            if stuck == b.false:
                continue  # none of this round's markings is dead
            dead = self._dead(enc, stuck)
            if dead is None:
                dead_open = True
                self.reason = (f"more than {_MOST_DEAD} dead markings to sort into "
                               f"terminal and not: the deadlock question is left open")
            elif dead != b.false:
                self.deadlock = _trace(enc, rings, dead)
            if self.deadlock is not None and self.stop_at_deadlock:
                break
        if self.want_fireable:
            self.fireable = frozenset(s.index for s in enc.steps
                                      if reached & (s.go | s.bad) != b.false)
        if self.want_home and frontier == b.false and self.unsafe is None:
            back = yield from _backward(enc, reached, rings[0])
            self.home = back == reached
            if not self.home:
                self.away = _trace(enc, rings, reached & ~back)


def symbolic_explore(
    net: Net,
    *,
    timeout: float | None = None,
    max_memory: int | None = None,
    max_states: int | None = None,
    stop_at_deadlock: bool = False,
    deadlocks: bool = True,
    fireable: bool = False,
    home: bool = False,
) -> SymbolicSpace:
    """Every marking of ``net`` reachable by 1-safe firings, symbolically (see module).

    Stops at the first firing that breaks 1-safety (:attr:`SymbolicSpace.unsafe`), with
    ``stop_at_deadlock`` after the round that found a dead marking
    (:attr:`SymbolicSpace.deadlock`), or when ``timeout`` seconds have passed
    or after the round that passed ``max_states`` markings (``complete`` false, with the
    reason).  ``max_memory`` bounds CUDD's tables (bytes).  ``deadlocks``, ``fireable``
    and ``home`` are :class:`SymbolicSearch`'s.

    >>> net = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["r"], "b": ["s"]},
    ...                     initial={"p": 1, "q": 1})
    >>> space = symbolic_explore(net)
    >>> space.complete, space.states, space.safe, space.deadlock.names
    (True, 4, True, ('a', 'b'))
    """
    if not available():
        raise CheckError(_MISSING)
    search = SymbolicSearch(net, max_memory=max_memory, max_states=max_states,
                            stop_at_deadlock=stop_at_deadlock, deadlocks=deadlocks,
                            fireable=fireable, home=home)
    started = time.monotonic()
    search.run(None if timeout is None else started + timeout)
    space = search.space(reason=f"timeout={timeout} s")
    search.close()
    return space
