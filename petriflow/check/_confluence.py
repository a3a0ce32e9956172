"""A reachability graph reduced by tau-confluence: internal steps that commute with
everything are taken eagerly, and only the markings they lead to are stored.

Used to compare models (:mod:`petriflow.equiv`).  A compiled graph is mostly bookkeeping:
a connection's ``c/i``, ``c/o``, ``c/no``, ``c/ni``, a node's ``to``, ``no``, ``ni``, and
every interleaving of those of different nodes.  Most of these steps are *confluent*, and
a confluent internal step never changes what a system can do.

**Structural confluence.**  A *rival* of an internal transition ``t`` is another
transition that consumes from a place ``t`` consumes from or reads, or reads a place ``t``
consumes from.  ``t`` is *confluent* when no rival is ever enabled together with it: the
two need places that a place invariant proves never to hold tokens together
(:class:`Exclusion`; in compiled graphs the colour variants of one place, a node's
``active`` and ``inactive``, a node's lock and its busy places), or it has no rival at
all.  Then nothing takes the tokens ``t`` needs while it is enabled, so it stays enabled
until it fires; and it takes no token an enabled transition needs, so it disables
nothing.  Both orders of ``t`` and any other enabled ``u`` lead to the same
marking (markings add up).  ``t`` is *strongly confluent* in the sense of J. F. Groote and
M. P. A. Sellink, "Confluence for process verification" (Theoretical Computer Science 170,
1996): for every ``m -t-> m1`` and ``m -u-> m2``, ``m1 -u-> m3`` and ``m2 -t-> m3``.
Its source and target are branching bisimilar (a confluent internal step is inert,
op. cit., theorem 4.3), so a state may be replaced by one its confluent steps lead to
(J. F. Groote and J. van de Pol, "State space reduction using partial tau-confluence",
MFCS 2000, LNCS 1893, prioritisation of confluent steps), provided nothing is ignored.

**Representatives.**  From a marking ``m`` the search fires confluent transitions, the
lowest index first, until none is enabled.  Confluent steps commute, so every maximal
sequence of them ends in the same marking: the *normal form* ``rep(m)``.  Where the
confluent steps go round a cycle instead (a source feeding only nodes that never choose),
the markings they reach from ``m`` are explored and ``rep(m)`` is the least marking of
their one terminal strongly connected component (one, since any two of these markings
have a common confluent successor).  Either way every transition enabled in a marking
that confluent steps reach from ``m`` is enabled in ``rep(m)`` (they never disable), so
nothing is ignored: the graph whose states are the representatives, with an edge
``rep(m) -u-> rep(m')`` for every non-confluent ``u`` enabled in ``rep(m)``, is branching
bisimilar to the full reachability graph when the confluent transitions are internal
(``m`` relates to ``rep(m)``; a confluent step of ``m`` is answered by standing still, any
other by the same transition, which commutes with the confluent steps in between).

Each edge stands for ``u`` followed by the confluent steps from ``m'`` to its
representative: :func:`expand_path` gives that firing sequence of the original net
(it recomputes them, as the search does, so nothing per edge is stored).  The markings
stored are reachable and the graph is a quotient of the full one; like the partial-order
reduction it preserves neither divergence, the number of deadlocks nor 1-safety.  Places
a state property reads must be kept out of the confluent transitions (``invisible``
excludes the transitions that touch them), so that the property has the same value in a
marking and its representative.
"""

from __future__ import annotations

import math
import time
from collections.abc import Collection, Sequence
from fractions import Fraction
from typing import Any

import numpy as np

from petriflow.check._bisim import tau_sccs
from petriflow.check._building import GraphBuilder
from petriflow.check._explore import ReachabilityGraph
from petriflow.check._stubborn import _Bits, _bits_of, _check_budget, _Counts, _Engine, _Unsafe
from petriflow.errors import CheckError
from petriflow.nets import Net

__all__ = [
    "CONFLUENT",
    "Confluence",
    "Exclusion",
    "confluent_graph",
    "confluent_transitions",
    "expand_path",
]

#: The ``space.method`` of a graph reduced by confluence.
CONFLUENT = "explicit+confluence"

#: The most markings explored to find the representative on a cycle of confluent steps.
_CYCLE_STATES = 200_000


class Exclusion:
    """Which places of a net never hold a token together, proved by place invariants.

    A set ``G`` of places is *exclusive* when some ``y >= 0`` with ``y · C = 0``,
    ``y_q >= 1`` on ``G`` and ``y · m0 < 2`` exists: then ``sum(m(q) for q in G) <=
    y · m = y · m0 < 2`` in every reachable marking (K. Lautenbach, "Linear algebraic
    techniques for place/transition nets", LNCS 254, 1987).  The linear program is solved
    in floating point (HiGHS) and its answer checked in exact integer arithmetic; a set
    whose answer fails the check is not proved.  Each invariant found is kept and answers
    later questions first; at most ``budget`` programs are solved.

    >>> from petriflow.nets import Net
    >>> net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
    ...                     post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    >>> Exclusion(net).exclusive({0, 1}), Exclusion(net.with_initial({"idle": 2})).exclusive({0, 1})
    (True, False)
    """

    def __init__(self, net: Net, budget: int = 300) -> None:
        self.net = net
        self.budget = budget
        self._incidence = np.asarray(net.incidence, dtype=np.int64)
        self._initial = np.asarray(net.initial, dtype=np.int64)
        self._found: list[tuple[np.ndarray, int]] = []
        self._tried: set[frozenset[int]] = set()

    def known(self, group: Collection[int]) -> bool:
        """Whether an invariant found so far makes ``group`` exclusive."""
        members = list(group)
        return any((whole[members] >= scale).all() for whole, scale in self._found)

    def exclusive(self, group: Collection[int]) -> bool:
        """Whether ``group`` is exclusive (asking the linear program when need be)."""
        if self.known(group):
            return True
        key = frozenset(int(p) for p in group)
        if key in self._tried or self.budget <= 0:
            return False
        self._tried.add(key)
        self.budget -= 1
        from scipy.optimize import linprog

        bounds = [(1.0 if p in key else 0.0, None) for p in range(len(self.net.places))]
        answer = linprog(self._initial.astype(float), A_eq=self._incidence.T.astype(float),
                         b_eq=np.zeros(self._incidence.shape[1]), bounds=bounds,
                         method="highs")
        if answer.status != 0 or answer.fun >= 1.5:
            return False
        y = [Fraction(float(v)).limit_denominator(1000) for v in answer.x]
        scale = math.lcm(*(v.denominator for v in y))
        whole = np.array([int(v * scale) for v in y], dtype=np.int64)  # exactly y * scale
        members = np.array(sorted(key), dtype=np.int64)
        if ((whole >= 0).all() and (whole[members] >= scale).all()
                and int(whole @ self._initial) < 2 * scale
                and not (whole @ self._incidence).any()):
            self._found.append((whole, scale))
            return True
        return False


def confluent_transitions(net: Net, invisible: Collection[int]) -> frozenset[int]:
    """The transitions of ``invisible`` that are structurally confluent (module docs).

    A transition ``u`` that could take a token ``t`` needs or read one ``t`` takes (a
    *rival*) does not spoil ``t``'s confluence when the two are never enabled together:
    one needs a place and the other another, and the two places are exclusive
    (:class:`Exclusion`).  The colour variants of one logical place (SEMANTICS.md 6: at
    most one is marked) and a node's ``active`` and ``inactive`` are proved first, since
    one invariant usually answers for many pairs.

    >>> from petriflow.nets import Net
    >>> net = Net.from_arcs(pre={"a": ["p"], "b": ["q"], "c": ["q"]},
    ...                     post={"a": ["q"], "b": ["p"], "c": ["p"]}, initial={"p": 1})
    >>> sorted(net.transitions[t].name for t in confluent_transitions(net, [0, 1, 2]))
    ['a']
    """
    exclusion = Exclusion(net)
    by_name: dict[str, list[int]] = {}
    for p, place in enumerate(net.places):
        if place.logical is not None:
            by_name.setdefault(place.logical, []).append(p)
        head, slash, role = place.name.rpartition("/")
        if slash and role in ("active", "inactive"):
            by_name.setdefault(head + "/activity", []).append(p)
    for group in by_name.values():
        if len(group) > 1:
            exclusion.exclusive(group)
    need = [{p for p, _ in (*net.pre[t], *net.read[t])} for t in range(len(net.transitions))]

    def apart(t: int, u: int) -> bool:
        """Whether ``t`` and ``u`` are never enabled together."""
        pairs = [(q, r) for q in sorted(need[t] - need[u]) for r in sorted(need[u] - need[t])]
        return (any(exclusion.known((q, r)) for q, r in pairs)
                or any(exclusion.exclusive((q, r)) for q, r in pairs[:4]))

    found = set()
    for t in sorted(set(invisible)):
        t = int(t)
        rivals = set()
        for p, _ in net.pre[t]:
            rivals |= set(net.consumers[p]) | set(net.readers[p])
        for p, _ in net.read[t]:
            rivals |= set(net.consumers[p])
        rivals.discard(t)
        if all(apart(t, u) for u in sorted(rivals)):
            found.add(t)
    return frozenset(found)


class _TooMany(Exception):
    """A cycle of confluent steps too large to search for its representative."""


class Confluence:
    """Representatives of markings under the confluent transitions ``mask`` of an engine."""

    def __init__(self, engine: _Engine[Any], mask: int) -> None:
        self.engine = engine
        self.mask = mask
        #: how many transitions are confluent
        self.confluent = mask.bit_count()
        net = engine.net
        # after t fires, only the transitions that need a place t fills can become enabled
        after = []
        for t in range(len(net.transitions)):
            touched = 1 << t
            for p, _ in net.post[t]:
                touched |= engine.touching[p]
            after.append(touched & mask)
        self._after = tuple(after)
        self._rep: dict[Any, Any] = {}
        #: the representatives on cycles of confluent steps
        self.cyclic: set[Any] = set()

    def rep(self, m: Any, ready: int | None = None) -> Any:
        """The representative of ``m`` (cached for every marking met on the way);
        ``ready``, when known, the confluent transitions ``m`` enables."""
        known = self._rep.get(m)
        if known is not None:
            return known
        found, _ = self.normalise(m, ready)
        return found

    def after(self, m: Any, ready: int, t: int) -> tuple[Any, int]:
        """The marking after ``t`` fires in ``m``, and the confluent transitions it
        enables, from ``ready``, those ``m`` enables: a confluent transition enabled in
        ``m`` stays enabled (its rivals are not enabled), and only those that need a place
        ``t`` fills can join."""
        at = self.engine.fire(m, t)
        kept = ready & ~self._after[t] & ~(1 << t)
        return at, kept | self.engine.enabled_among(at, self._after[t])

    def normalise(self, m: Any, ready: int | None = None, *,
                  remember: bool = True) -> tuple[Any, list[int]]:
        """``(rep(m), the confluent firing sequence from m to it)``."""
        walk: dict[Any, None] = {m: None}
        path: list[int] = []
        at = m
        if ready is None:
            ready = self.engine.enabled_among(at, self.mask)
        while ready:
            t = (ready & -ready).bit_length() - 1
            at, ready = self.after(at, ready, t)
            path.append(t)
            if at in walk:
                at, path = self._on_cycle(m)
                break
            walk[at] = None
        if remember:
            for x in walk:
                self._rep[x] = at
        return at, path

    def _on_cycle(self, m: Any) -> tuple[Any, list[int]]:
        """The least marking of the terminal component of the confluent steps from ``m``,
        and a shortest confluent firing sequence to it."""
        engine, mask = self.engine, self.mask
        index: dict[Any, int] = {m: 0}
        states = [m]
        parent: list[tuple[int, int]] = [(-1, -1)]
        src: list[int] = []
        dst: list[int] = []
        head = 0
        while head < len(states):
            if len(states) > _CYCLE_STATES:
                raise _TooMany(f"the confluent internal steps go round more than "
                               f"{_CYCLE_STATES} markings")
            x = states[head]
            for t in _bits_of(engine.enabled_among(x, mask)):
                y = engine.fire(x, t)
                j = index.get(y)
                if j is None:
                    j = index[y] = len(states)
                    states.append(y)
                    parent.append((head, t))
                src.append(head)
                dst.append(j)
            head += 1
        n = len(states)
        comp = np.asarray(tau_sccs(n, np.asarray(src, dtype=np.int64),
                                   np.zeros(len(src), dtype=np.int64),
                                   np.asarray(dst, dtype=np.int64)), dtype=np.int64)
        leaves = np.ones(int(comp.max()) + 1, dtype=np.bool_)
        s, d = np.asarray(src, dtype=np.int64), np.asarray(dst, dtype=np.int64)
        leaves[comp[s][comp[s] != comp[d]]] = False
        members = [i for i in range(n) if leaves[comp[i]]]
        best = min(members, key=states.__getitem__)
        for i in range(n):
            self._rep[states[i]] = states[best]
        self.cyclic.add(states[best])
        path: list[int] = []
        at = best
        while at:
            at, t = parent[at]
            path.append(t)
        return states[best], path[::-1]


def expand_path(confluence: Confluence, edges: Sequence[int]) -> tuple[list[int], int]:
    """The firing sequence of the original net behind a path of the reduced graph (its
    edges' transitions, from its initial state): the confluent steps from the initial
    marking to its representative, then per edge its transition and the confluent steps
    after it.  Returns the sequence and the length of its part up to the last edge's own
    transition (what follows is bookkeeping that changes nothing the observer sees)."""
    engine = confluence.engine
    at, steps = confluence.normalise(engine.initial(), remember=False)
    fired = list(steps)
    cut = len(fired)
    for t in edges:
        fired.append(t)
        cut = len(fired)
        at, more = confluence.normalise(engine.fire(at, t), remember=False)
        fired += more
    return fired, cut


def _search(engine: _Engine[Any], conf: int, max_states: int | None,
            timeout: float | None, max_memory: int | None, started: float,
            ) -> tuple[ReachabilityGraph, Confluence]:
    net = engine.net
    deadline = None if timeout is None else started + timeout
    confluence = Confluence(engine, conf)
    others = ((1 << len(net.transitions)) - 1) & ~conf
    try:
        start = confluence.rep(engine.initial())
    except _TooMany:
        # no representative of the initial marking: search without taking steps eagerly
        confluence = Confluence(engine, 0)
        conf, others = 0, (1 << len(net.transitions)) - 1
        start = engine.initial()
    built = GraphBuilder(engine, start, max_states, max_memory)
    states = built.states
    reason = None
    deadlocks = 0
    head = 0
    while head < len(states) and reason is None:
        if deadline is not None and time.monotonic() > deadline:
            reason = f"timeout={timeout:g} s reached"
            break
        m = states[head]
        enabled = engine.enabled_among(m, others)
        # a representative enables confluent transitions only on a cycle of them
        ready = engine.enabled_among(m, conf) if m in confluence.cyclic else 0
        deadlocks += not enabled and not ready
        for t in _bits_of(enabled):
            try:
                successor = confluence.rep(*confluence.after(m, ready, t))
            except _TooMany as error:
                reason = str(error)
                break
            reason = built.edge(head, t, successor)
            if reason is not None:
                break
        head += 1
    graph = built.graph(reason, head, deadlocks, started, CONFLUENT if conf else "explicit")
    return graph, confluence


def confluent_graph(net: Net, invisible: Collection[int], *, max_states: int | None = None,
                    timeout: float | None = None, max_memory: int | None = None,
                    ) -> tuple[ReachabilityGraph, Confluence]:
    """The reachability graph of ``net`` over the representatives of its markings under
    the confluent transitions of ``invisible`` (module documentation), branching
    bisimilar to the full one when the transitions of ``invisible`` are internal.

    Returns the graph (``space.method`` is ``"explicit+confluence"``; its edges are
    labelled with the non-confluent transition each starts with; with no ``invisible``
    transitions it is the full reachability graph, ``"explicit"``, explored within its
    budgets to the letter, as the vectorised explorer's graph construction after a
    timeout is not) and the
    :class:`Confluence` that :func:`expand_path` needs to turn a path into real firings.

    >>> from petriflow.nets import Net
    >>> net = Net.from_arcs(pre={"a": ["p"], "b": ["q"], "go": ["p2", "q2"]},
    ...                     post={"a": ["p2"], "b": ["q2"], "go": ["r"]},
    ...                     initial={"p": 1, "q": 1})
    >>> graph, _ = confluent_graph(net, [0, 1])
    >>> len(graph), [net.transitions[t].name for t in graph.transitions]
    (2, ['go'])
    """
    _check_budget("max_states", max_states, True)
    _check_budget("timeout", timeout, False)
    _check_budget("max_memory", max_memory, True)
    n = len(net.transitions)
    wrong = [t for t in invisible if not (isinstance(t, int | np.integer) and 0 <= t < n)]
    if wrong:
        raise CheckError(f"invisible names transition {wrong[0]!r}, but net {net.name!r} has "
                         f"transitions 0..{n - 1}")
    conf = sum(1 << t for t in confluent_transitions(net, invisible)) if invisible else 0
    started = time.monotonic()
    if net.is_ordinary and all(k <= 1 for k in net.initial):
        try:
            return _search(_Bits(net), conf, max_states, timeout, max_memory, started)
        except _Unsafe:
            pass
    return _search(_Counts(net), conf, max_states, timeout, max_memory, started)
