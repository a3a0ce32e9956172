"""Structural reductions that keep the answer: smaller nets for the property checks.

A compiled graph is mostly bookkeeping: every node and every connection adds transitions
that fire in a fixed order (``n/ti`` then ``n/to``, ``c/i`` then ``c/o``, ``c/no`` then
``c/ni``), and the interleavings of those steps are what makes the state space explode.
The rules here remove or fuse such places and transitions *before* any search, each only
where the asked property class allows it (:data:`DEADLOCK`, :data:`SAFE` or
:data:`COVER`):

- :func:`dead_parts`: transitions that can never fire and places that can never be marked,
  found by a least fixpoint over the structure;
- :func:`constant_places`: places no transition changes (only read, or not used at all);
- :func:`neutral_transitions`: transitions that give back exactly what they take;
- :func:`duplicate_transitions`: transitions with the same arcs as another;
- :func:`post_agglomerate`: a place whose only consumer takes nothing else is emptied
  at once, so that consumer is fused onto each producer;
- :func:`pre_agglomerate`: a transition nothing can disable is put off until its output
  is taken, and fused into each consumer of it.

Each rule is a function from the net being reduced (a frozen value) to a new one (the
same value when it does not apply); :func:`reduce_net` applies them to a fixpoint and
returns a :class:`Reduction`.  A
:class:`Reduction` records, per transition of the reduced net, the firing sequence of the
original net it stands for, so a trace found on the reduced net is lifted back
(:meth:`Reduction.lift`) and checked with :func:`~petriflow.nets.fire` on the original.

What is preserved.  For :data:`COVER` and :data:`SAFE`, *coverability* over the kept
places: every marking of the reduced net is one of the original's (on the kept places,
the removed ones holding their fill values: 0 for an agglomerated or never-marked
place, the initial count of a constant place), and for every marking the original
reaches, the reduced net reaches one with at least as many tokens on each kept place.
A token waiting on a post-agglomerated place only ever adds tokens to kept places once
it moves on, so firing the waiting consumer gives such a marking; pre-agglomeration
puts a transition off, and the marking where it has not fired yet holds more on its
input places and the same on every other kept place.  So a condition whose violations
are closed upwards (two tokens on a place, or on a set of places: :data:`COVER` with
those places kept) is violated in the original exactly when it is in the reduced net.
For :data:`SAFE` every place is asked about, so a place is only removed once it is
proved to hold at most one token; then 1-safety of the reduced net answers for every
place of the original.

For deadlocks, a dead marking of the original is a stable one (a token on a
post-agglomerated place enables its consumer), except that pre-agglomeration also puts
off a transition that nothing can disable: a dead marking of the reduced net stands for
the original's once those delayed transitions have fired (:meth:`Reduction.lift` fires
them), and terminal places are kept out of the way of that rule (``keep``).

Reachable-state *counts* are not preserved: the reduced net has fewer markings (the
intermediate ones of each fused sequence are gone), and the checkers report the reduced
net's count, saying so.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from petriflow.check._result import Trace
from petriflow.errors import CheckError
from petriflow.nets import Marking, Net, Place, Transition, fire

__all__ = [
    "COVER",
    "DEADLOCK",
    "SAFE",
    "Reduction",
    "constant_places",
    "dead_parts",
    "duplicate_transitions",
    "neutral_transitions",
    "post_agglomerate",
    "pre_agglomerate",
    "reduce_net",
]

#: Property classes a reduction may be asked to preserve.
DEADLOCK = "deadlock"
SAFE = "safe"
COVER = "cover"
_CLASSES = (DEADLOCK, SAFE, COVER)
#: Post-agglomeration fuses each producer with each consumer; it is applied only where
#: that makes no more than this many transitions.
_MOST_FUSED = 8

Arcs = tuple[tuple[int, int], ...]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True, slots=True)
class _T:
    """A transition of the net being reduced: arcs over original place indices, and the
    original firing sequence it stands for."""

    pre: Arcs
    post: Arcs
    read: Arcs
    steps: tuple[int, ...]
    name: str
    info: Transition


@dataclass(frozen=True, slots=True)
class Reduction:
    """A net reduced for one property class, and how to read its answers back.

    ``net`` is the reduced net; ``original`` the net it came from.  ``kept[i]`` is the
    original index of the reduced net's place ``i``; ``fill`` holds, per original place,
    the count a removed place holds at every stable marking (kept places: their initial
    count, unused).  ``steps[t]`` is the original firing sequence of reduced transition
    ``t``.  ``rules`` counts what each rule removed.
    """

    original: Net
    net: Net
    kept: tuple[int, ...]
    fill: tuple[int, ...]
    steps: tuple[tuple[int, ...], ...]
    rules: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0
    #: Pre-agglomerated sequences (consumed arcs of the composite, original steps), fired
    #: after a lifted trace while enabled.
    delayed: tuple[tuple[Arcs, tuple[int, ...]], ...] = ()

    @property
    def removed_anything(self) -> bool:
        """Whether the reduced net is smaller than the original."""
        return (len(self.net.places) < len(self.original.places)
                or len(self.net.transitions) < len(self.original.transitions))

    def summary(self) -> dict[str, object]:
        """Places and transitions before and after, and what each rule removed."""
        return {"places": [len(self.original.places), len(self.net.places)],
                "transitions": [len(self.original.transitions), len(self.net.transitions)],
                "rules": dict(self.rules), "seconds": round(self.seconds, 6)}

    def expand(self, marking: Sequence[int]) -> Marking:
        """The original net's stable marking that a marking of the reduced net stands for.

        >>> net = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["q"], "b": ["r"]},
        ...                     initial={"p": 1})
        >>> r = reduce_net(net, DEADLOCK)
        >>> r.expand(r.net.initial) == net.initial
        True
        """
        counts = list(self.fill)
        for i, p in enumerate(self.kept):
            counts[p] = int(marking[i])
        return Marking(counts)

    def expand_rows(self, counts: IntArray) -> IntArray:
        """:meth:`expand` for the rows of a ``(markings, places)`` array."""
        out = np.empty((len(counts), len(self.fill)), dtype=np.int64)
        out[:] = np.asarray(self.fill, dtype=np.int64)
        out[:, list(self.kept)] = counts
        return out

    def lift(self, trace: Trace) -> Trace:
        """The original net's firing sequence for a trace of the reduced net, fired there.

        Raises ``AssertionError`` if it does not fire or ends anywhere but at the expanded
        final marking: that would be a bug in a rule.

        >>> net = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["q"], "b": ["r"]},
        ...                     initial={"p": 1})
        >>> r = reduce_net(net, DEADLOCK)
        >>> [t.name for t in r.net.transitions]
        ['a;b']
        >>> r.lift(Trace(r.net, (0,), r.net.marking({"r": 1}))).names
        ('a', 'b')
        """
        if trace.net != self.net:
            raise AssertionError("lift a trace of this reduction's net")
        marking = self.original.initial
        steps: list[int] = []
        for t in trace.transitions:
            for u in self.steps[t]:
                marking = fire(self.original, marking, u)
                steps.append(u)
        if marking != self.expand(trace.final):
            raise AssertionError(f"the lifted trace of net {self.original.name!r} ends at "
                                 f"another marking than the reduced one stands for")
        # A pre-agglomerated transition was put off; a dead marking of the original is
        # reached once every one enabled has fired (each consumes only its own inputs).
        progressed = True
        while progressed:
            progressed = False
            for need, sequence in self.delayed:
                while all(marking[p] >= w for p, w in need):
                    for u in sequence:
                        marking = fire(self.original, marking, u)
                        steps.append(u)
                    progressed = True
        return Trace(self.original, tuple(steps), marking)


# -- the working form ------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class _Work:
    """The net being reduced: transitions by a stable id, places by original index."""

    original: Net
    trans: dict[int, _T]
    places: frozenset[int]
    fill: tuple[int, ...]
    rules: dict[str, int]
    next_id: int
    #: Places no agglomeration may remove or delay tokens on (a property names them).
    protected: frozenset[int] = frozenset()
    #: Original transition sequences delayed by pre-agglomeration, with the arcs of
    #: their composite: fired after a lifted trace as long as they are enabled.
    delayed: tuple[tuple[Arcs, tuple[int, ...]], ...] = ()
    #: Original places proved never to hold two tokens (:func:`_one_token`), and those
    #: its search gave up on (not tried again: a search costs).
    one_token: frozenset[int] = frozenset()
    no_proof: frozenset[int] = frozenset()
    #: The search steps those proofs may still take in this reduction.
    proof_steps: _Steps = field(default_factory=lambda: _Steps(_PROOF_BUDGET))

    def users(self) -> tuple[dict[int, set[int]], dict[int, set[int]], dict[int, set[int]]]:
        """Per kept place: consumers, producers, readers (transition ids)."""
        cons: dict[int, set[int]] = {p: set() for p in self.places}
        prod: dict[int, set[int]] = {p: set() for p in self.places}
        read: dict[int, set[int]] = {p: set() for p in self.places}
        for i, t in self.trans.items():
            for table, arcs in ((cons, t.pre), (prod, t.post), (read, t.read)):
                for p, _ in arcs:
                    table[p].add(i)
        return cons, prod, read

    def counted(self, rule: str, n: int) -> dict[str, int]:
        rules = dict(self.rules)
        if n:
            rules[rule] = rules.get(rule, 0) + n
        return rules


def _start(net: Net) -> _Work:
    trans = {t: _T(net.pre[t], net.post[t], net.read[t], (t,), net.transitions[t].name,
                   net.transitions[t]) for t in range(len(net.transitions))}
    return _Work(net, trans, frozenset(range(len(net.places))), tuple(net.initial), {},
                 len(net.transitions))


def _finish(work: _Work, seconds: float) -> Reduction:
    net = work.original
    kept = tuple(sorted(work.places))
    index = {p: i for i, p in enumerate(kept)}
    ids = sorted(work.trans)
    ts = [work.trans[i] for i in ids]

    def renumber(arcs: Arcs) -> Arcs:
        return tuple(sorted((index[p], w) for p, w in arcs))

    places: list[Place] = [net.places[p] for p in kept]
    transitions: list[Transition] = []
    taken: set[str] = set()
    for t in ts:
        name = t.name
        while name in taken:  # original names holding ';' could spell a fused one
            name += "'"
        taken.add(name)
        transitions.append(t.info if name == t.info.name else replace(t.info, name=name))
    reduced = Net(net.name, places, transitions, tuple(renumber(t.pre) for t in ts),
                  tuple(renumber(t.post) for t in ts), tuple(renumber(t.read) for t in ts),
                  [net.initial[p] for p in kept])
    return Reduction(net, reduced, kept, work.fill, tuple(t.steps for t in ts),
                     dict(work.rules), seconds, work.delayed)


#: How many supports the search for a one-token sub-invariant tries per place, and the
#: most places one may have.
_PROOF_STEPS = 2000
_PROOF_PLACES = 24
#: The steps all those searches may take in one reduction (the rest keep their places).
#: Counted in work, not seconds, so that a net reduces the same on a loaded machine.
_PROOF_BUDGET = 150_000


@dataclass(slots=True)
class _Steps:
    """The proof-search steps one reduction has left; shared by every copy of its
    :class:`_Work`."""

    left: int


def _one_token(trans: dict[int, _T], fill: Sequence[int], budget: _Steps,
               prod: dict[int, set[int]], cons: dict[int, set[int]], p: int,
               ) -> frozenset[int] | None:
    """Places that provably never hold two tokens, ``p`` among them, or ``None``.

    A depth-first search for a support ``S`` holding ``p`` whose indicator ``y`` is a
    sub-invariant (no transition adds to ``y · m``) with ``y · m0 <= 1``; then no
    reachable marking puts two tokens on ``S`` in all (Silva, Teruel, Colom 1998).  A
    transition that adds to ``S`` gets one of its input places added, in turn.  The
    markings of the net being reduced keep, on its places, the maxima of the original's
    (see the module docstring), so the bound holds in the original too; so the answer is
    a fact about the original places and stays true for the rest of the reduction.
    """
    steps = 0
    delta: dict[int, dict[int, int]] = {}  # per writer met: its effect on each place

    def effect(i: int) -> dict[int, int]:
        found = delta.get(i)
        if found is None:
            t = trans[i]
            found = dict(t.post)
            for q, w in t.pre:
                found[q] = found.get(q, 0) - w
            delta[i] = found
        return found

    gains: dict[int, int] = {}  # per producer of a place of the support: what it adds

    def widen(support: frozenset[int], q: int) -> list[tuple[int, int | None]]:
        # ``support`` now holds ``q``: update ``gains``, returning how to undo that
        undo: list[tuple[int, int | None]] = []
        for i in sorted(prod[q] | cons[q]):
            if i in gains:
                undo.append((i, gains[i]))
                gains[i] += effect(i).get(q, 0)
            elif i in prod[q]:
                undo.append((i, None))
                gains[i] = sum(w for r, w in effect(i).items() if r in support)
        return undo

    def narrow(undo: list[tuple[int, int | None]]) -> None:
        for i, g in reversed(undo):
            if g is None:
                del gains[i]
            else:
                gains[i] = g

    def grow(support: frozenset[int], tokens: int) -> frozenset[int] | None:
        nonlocal steps
        steps += 1
        budget.left -= 1
        if steps > _PROOF_STEPS or budget.left < 0:
            steps = _PROOF_STEPS + 1
            return None
        i = min((i for i, g in gains.items() if g > 0), default=None)
        if i is None:
            return support
        if gains[i] > 1 or len(support) >= _PROOF_PLACES:
            return None
        writer = trans[i]
        options = sorted((q for q, w in writer.pre if q not in support and w == 1
                          and tokens + fill[q] <= 1),
                         key=lambda q: (len(prod[q]), fill[q], q))
        for q in options:
            wider = support | {q}
            undo = widen(wider, q)
            found = grow(wider, tokens + fill[q])
            narrow(undo)
            if found is not None or steps > _PROOF_STEPS:
                return found
        return None

    if fill[p] > 1:
        return None
    start = frozenset((p,))
    widen(start, p)
    return grow(start, fill[p])


def _proved(work: _Work, live: _Live, p: int, safe: set[int], gave_up: set[int]) -> bool:
    """Whether ``p`` is proved to hold at most one token: in ``safe`` already, or by a
    new proof (whose places join ``safe``); a place no proof was found for joins
    ``gave_up`` and is not tried again."""
    if p in safe:
        return True
    proof = (None if p in gave_up or work.proof_steps.left <= 0
             else _one_token(live.trans, work.fill, work.proof_steps, live.prod, live.cons, p))
    if proof is None:
        gave_up.add(p)
        return False
    safe |= proof
    return True


class _Live:
    """The users of each place, kept up to date while a rule fuses transitions, and the
    places still to look at (a place goes back on the list when its users change)."""

    def __init__(self, work: _Work) -> None:
        self.trans = dict(work.trans)
        self.cons, self.prod, self.read = work.users()
        self.todo = sorted(work.places, reverse=True)
        self.queued = set(self.todo)

    def next(self) -> int | None:
        while self.todo:
            p = self.todo.pop()
            self.queued.discard(p)
            if p in self.cons:  # not removed since it was queued
                return p
        return None

    def remove(self, i: int) -> _T:
        t = self.trans.pop(i)
        for table, arcs in ((self.cons, t.pre), (self.prod, t.post), (self.read, t.read)):
            for q, _ in arcs:
                table[q].discard(i)
                self._again(q)
        return t

    def add(self, i: int, t: _T) -> None:
        self.trans[i] = t
        for table, arcs in ((self.cons, t.pre), (self.prod, t.post), (self.read, t.read)):
            for q, _ in arcs:
                table[q].add(i)
                self._again(q)

    def drop_place(self, p: int) -> None:
        for table in (self.cons, self.prod, self.read):
            del table[p]

    def _again(self, q: int) -> None:
        if q not in self.queued and q in self.cons:
            self.queued.add(q)
            self.todo.append(q)


# -- the rules -------------------------------------------------------------------------


def dead_parts(work: _Work, goal: str) -> _Work:
    """Remove the transitions that can never fire and the places never marked.

    Source: the structural dead-transition rule of the MCC tools (Bønneland et al.,
    TAPAAL rule "dead transitions"; Thierry-Mieg 2020, section 4.2).  A place is
    *markable* if it is initially marked or some transition that may fire produces into
    it; a transition may fire only if every place it consumes or reads is markable (the
    least fixpoint over-approximates what fires).  The rest never fires and never holds a
    token in any reachable marking.  Preserves the reachable markings exactly (the removed
    places are always empty), hence every property class here.
    """
    markable = {p for p in work.places if work.fill[p] > 0}
    alive: set[int] = set()
    changed = True
    while changed:
        changed = False
        for i, t in work.trans.items():
            if i not in alive and all(p in markable for p, _ in t.pre + t.read):
                alive.add(i)
                changed = True
                markable.update(p for p, _ in t.post)
    dead_t = set(work.trans) - alive
    dead_p = set(work.places) - markable
    if not dead_t and not dead_p:
        return work
    rules = work.counted("dead transitions", len(dead_t))
    rules = replace(work, rules=rules).counted("never-marked places", len(dead_p))
    return replace(work, trans={i: t for i, t in work.trans.items() if i in alive},
                   places=work.places - dead_p, rules=rules)


def constant_places(work: _Work, goal: str) -> _Work:
    """Remove the places whose count no transition changes.

    Source: TAPAAL's rule for places with no effect (Bønneland et al. 2019, rule "A")
    and ITS-Tools' constant-place rule (Thierry-Mieg 2020).  A place that every
    transition touching it gives back what it takes (only read arcs, or a consumed and a
    produced arc of one weight, as a node's lock once its steps are fused) holds its
    initial count ``n`` forever: a transition needing ``w <= n`` of it loses those arcs,
    one needing more never fires and is removed.  Preserves the reachable markings (the
    place's count is ``n`` in each), hence deadlocks; for 1-safety only a place with
    ``n <= 1`` is removed (one with more is unsafe at once and is kept for the search to
    report).
    """
    cons, prod, _ = work.users()
    constant = set()
    for p in work.places:
        if goal == SAFE and work.fill[p] > 1:
            continue  # unsafe from the start: kept for the search to report
        users = cons[p] | prod[p]
        if all(dict(work.trans[i].pre).get(p, 0) == dict(work.trans[i].post).get(p, 0)
               for i in users):
            constant.add(p)
    if not constant:
        return work
    trans: dict[int, _T] = {}
    dead = 0
    for i, t in work.trans.items():
        need: dict[int, int] = {}
        for p, w in t.pre + t.read:  # a consumed and a read arc: the larger weight
            if p in constant:
                need[p] = max(w, need.get(p, 0))
        if any(w > work.fill[p] for p, w in need.items()):
            dead += 1
            continue
        if not need:
            trans[i] = t
            continue
        trans[i] = replace(t, pre=tuple(a for a in t.pre if a[0] not in constant),
                           post=tuple(a for a in t.post if a[0] not in constant),
                           read=tuple(a for a in t.read if a[0] not in constant))
    rules = replace(work, rules=work.counted("constant places", len(constant))).counted(
        "dead transitions", dead)
    return replace(work, trans=trans, places=work.places - constant, rules=rules)


def neutral_transitions(work: _Work, goal: str) -> _Work:
    """Remove the transitions that give back exactly what they consume (not for deadlocks).

    Source: TAPAAL's rule for transitions without effect (Bønneland et al. 2019, rule
    "B").  Firing such a transition leaves the marking as it was, so the reachable
    markings do not change without it: reachability of any place predicate, 1-safety
    included, is preserved.  Not for deadlocks: its enabledness alone keeps a marking
    from being dead, so it is never applied there.
    """
    if goal == DEADLOCK:
        return work
    neutral = {i for i, t in work.trans.items() if t.pre == t.post}
    if not neutral:
        return work
    return replace(work, trans={i: t for i, t in work.trans.items() if i not in neutral},
                   rules=work.counted("neutral transitions", len(neutral)))


def duplicate_transitions(work: _Work, goal: str) -> _Work:
    """Remove every transition with exactly the arcs of an earlier one.

    Source: the parallel-transition rule (Berthelot 1986; TAPAAL's rule "parallel
    transitions", Bønneland et al. 2019).  Two transitions with the same consumed,
    produced and read arcs are enabled in the same markings and lead to the same one, so
    one of them is enough: the reachable markings and the dead markings are unchanged.
    A trace through the removed one is lifted through the kept one.
    """
    seen: dict[tuple[Arcs, Arcs, Arcs], int] = {}
    dropped: set[int] = set()
    for i in sorted(work.trans):
        t = work.trans[i]
        key = (t.pre, t.post, t.read)
        if key in seen:
            dropped.add(i)
        else:
            seen[key] = i
    if not dropped:
        return work
    return replace(work, trans={i: t for i, t in work.trans.items() if i not in dropped},
                   rules=work.counted("duplicate transitions", len(dropped)))


def _merge(a: Arcs, b: Arcs, minus: int | None = None) -> Arcs:
    total: dict[int, int] = {}
    for p, w in a + b:
        if p != minus:
            total[p] = total.get(p, 0) + w
    return tuple(sorted(total.items()))


def post_agglomerate(work: _Work, goal: str) -> _Work:
    """Fuse the consumers of a place that is emptied as soon as it is marked.

    Source: Berthelot's post-agglomeration (Berthelot, "Transformations and
    decompositions of nets", 1986), in the form of Thierry-Mieg, "Structural reductions
    revisited" (Petri Nets 2020, rule "post agglomeration") and Bønneland et al. (TAPAAL,
    rule "D").  Condition on place ``p``: it is initially empty and read by no
    transition; its producers ``H`` and consumers ``F`` are disjoint and not empty;
    every ``h`` in ``H`` puts one token on it; every ``f`` in ``F`` consumes one token
    from ``p`` and nothing else, and reads nothing.  Then each ``f`` is enabled from the
    moment a token reaches ``p`` until it fires, and nothing else can take that token, so
    firing it at once only brings its output tokens forward: every firing sequence can be
    reordered so that each ``f`` directly follows an ``h``, reaching the same marking
    with ``p`` empty.  The rule replaces ``H`` and ``F`` by the fused ``h;f`` and removes
    ``p``.  Preserves the stable reachable markings (the others have tokens on ``p``) and
    every dead marking (a marked ``p`` enables an ``f``), so deadlock freedom; since the
    waiting ``f`` only add tokens, the maximum count of every kept place too, so 1-safety
    of the kept places.  For 1-safety ``p`` itself must be proved to hold at most one
    token (:func:`_one_token`) before it is removed.  Applied where
    ``|H| * |F| <= max(|H| + |F|, _MOST_FUSED)``.
    """
    live = _Live(work)
    trans, cons, prod, read = live.trans, live.cons, live.prod, live.read
    places = set(work.places)
    fused = 0
    next_id = work.next_id
    safe, gave_up = set(work.one_token), set(work.no_proof)
    while (p := live.next()) is not None:
        if p in work.protected or work.fill[p] or read[p] or not cons[p] or not prod[p]:
            continue
        hs, fs = sorted(prod[p]), sorted(cons[p])
        if set(hs) & set(fs) or len(hs) * len(fs) > max(len(hs) + len(fs), _MOST_FUSED):
            continue
        if any(trans[f].pre != ((p, 1),) or trans[f].read for f in fs):
            continue
        if any(dict(trans[h].post).get(p) != 1 for h in hs):
            continue
        if goal == SAFE and not _proved(work, live, p, safe, gave_up):
            continue
        removed_h = [live.remove(h) for h in hs]
        removed_f = [live.remove(f) for f in fs]
        for th in removed_h:
            for tf in removed_f:
                live.add(next_id, _T(th.pre, _merge(th.post, tf.post, minus=p), th.read,
                                     th.steps + tf.steps, f"{th.name};{tf.name}", th.info))
                next_id += 1
        live.drop_place(p)
        places.discard(p)
        fused += 1
    return _agglomerated(work, "post-agglomeration", fused, safe, gave_up, trans, places,
                         next_id, work.delayed)


def pre_agglomerate(work: _Work, goal: str) -> _Work:
    """Delay a transition that nothing can disable until its output is needed.

    Source: Berthelot's pre-agglomeration (Berthelot 1986), in the form of Thierry-Mieg,
    "Structural reductions revisited" (Petri Nets 2020, rule "pre agglomeration") and
    Bønneland et al. (TAPAAL, rule "E").  Condition on place ``p`` and its one producer
    ``h``: ``p`` is initially empty, read by nothing, and its consumers ``F`` (not ``h``,
    not empty) each take one token from it; ``h`` puts one token on ``p`` and produces
    nothing else, reads nothing, and consumes from places (at least one) that no other
    transition consumes or reads.  Once enabled, ``h`` stays enabled until it fires, and
    its firing only matters to ``F``: it can be put off until just before an ``f``, so
    ``h`` and ``p`` are replaced by the fused ``h;f``.  For deadlocks only: a dead
    marking of the reduced net is one of the original's once every enabled delayed
    ``h`` has fired (they consume only their own inputs, so that ends), and every dead
    marking of the original is one of the reduced net's with those ``h`` not yet fired;
    a lifted trace is completed by those firings (:meth:`Reduction.lift`).  For 1-safety
    of the kept places: every marking of the reduced net is the original's before the
    delayed ``h`` fire, and the original's with ``p`` empty are matched by such a marking
    with the tokens of ``h``'s unfired firings still on its input places, so the maximum
    count of every kept place is the same; ``p`` itself must first be proved to hold at
    most one token (:func:`_one_token`), and a lifted trace is not completed (the
    marking it ends at is the one found).  Places a property names (``protected``) are
    neither ``p`` nor an input of ``h``.
    """
    live = _Live(work)
    trans, cons, prod, read = live.trans, live.cons, live.prod, live.read
    places = set(work.places)
    next_id = work.next_id
    delayed = list(work.delayed)
    fused = 0
    safe, gave_up = set(work.one_token), set(work.no_proof)
    while (p := live.next()) is not None:
        if (p in work.protected or work.fill[p] or read[p] or not cons[p]
                or len(prod[p]) != 1):
            continue
        (h,) = prod[p]
        th = trans[h]
        fs = sorted(cons[p])
        if h in cons[p] or th.post != ((p, 1),) or th.read or not th.pre:
            continue
        if len(fs) > _MOST_FUSED:
            continue
        if any(q in work.protected or cons[q] != {h} or read[q] for q, _ in th.pre):
            continue
        if any(dict(trans[f].pre).get(p) != 1 for f in fs):
            continue
        if goal == SAFE and not _proved(work, live, p, safe, gave_up):
            continue
        live.remove(h)
        for f in fs:
            tf = live.remove(f)
            live.add(next_id, _T(_merge(th.pre, tf.pre, minus=p), tf.post, tf.read,
                                 th.steps + tf.steps, f"{th.name};{tf.name}", tf.info))
            next_id += 1
        if goal == DEADLOCK:
            delayed.append((th.pre, th.steps))
        live.drop_place(p)
        places.discard(p)
        fused += 1
    return _agglomerated(work, "pre-agglomeration", fused, safe, gave_up, trans, places,
                         next_id, tuple(delayed))


def _agglomerated(work: _Work, rule: str, fused: int, safe: set[int], gave_up: set[int],
                  trans: dict[int, _T], places: set[int], next_id: int,
                  delayed: tuple[tuple[Arcs, tuple[int, ...]], ...]) -> _Work:
    """``work`` after an agglomeration ``rule`` removed ``fused`` places (none: only the
    one-token proofs it found, ``safe`` and ``gave_up``, are kept)."""
    proved = replace(work, one_token=frozenset(safe), no_proof=frozenset(gave_up))
    if not fused:
        return proved
    return replace(proved, trans=trans, places=frozenset(places), next_id=next_id,
                   delayed=delayed, rules=work.counted(rule, fused))


Rule = Callable[[_Work, str], _Work]
#: The rules in the order they are tried, each pass.
RULES: tuple[Rule, ...] = (dead_parts, constant_places, neutral_transitions,
                           duplicate_transitions, post_agglomerate, pre_agglomerate)


def reduce_net(net: Net, goal: str, *, keep: Iterable[str] = (), delay: bool = True,
               rules: Sequence[Rule] = RULES) -> Reduction:
    """``net`` reduced by ``rules`` to a fixpoint, for the property class ``goal``.

    Parameters
    ----------
    net : Net
        Any place/transition net.
    goal : str
        :data:`DEADLOCK` (deadlock freedom, terminal markings judged on the expanded
        marking), :data:`SAFE` (1-safety of every place of ``net``) or :data:`COVER`
        (coverability of markings of the ``keep`` places: a condition on them whose
        violations are closed upwards, judged on the expanded marking).
    keep : place names
        Places that must stay (those a property names, so that it can be judged on the
        reduced net): no agglomeration removes them or delays tokens on them.
    delay : bool
        Allow :func:`pre_agglomerate` (deadlocks only).  Turn it off when terminal
        markings are judged by a predicate over whole markings: the reduced net's dead
        markings stand for the original's only once the delayed transitions have fired.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"go": ["idle"], "work": ["busy"], "back": ["done"]},
    ...                     post={"go": ["busy"], "work": ["done"], "back": ["idle"]},
    ...                     initial={"idle": 1})
    >>> r = reduce_net(net, DEADLOCK)
    >>> r.summary()["places"], r.summary()["transitions"], r.rules
    ([3, 0], [3, 1], {'post-agglomeration': 2, 'constant places': 1})
    >>> [t.name for t in r.net.transitions]
    ['go;work;back']
    """
    if goal not in _CLASSES:
        raise CheckError(f"reduce_net: goal {goal!r} is not a property class; choose from: "
                         f"{', '.join(_CLASSES)}")
    started = time.monotonic()
    work = replace(_start(net), protected=frozenset(net.place_id(p) for p in keep))
    chosen = [rule for rule in rules if delay or rule is not pre_agglomerate]
    while True:
        before = (len(work.trans), len(work.places), work.rules)
        for rule in chosen:
            work = rule(work, goal)
        if (len(work.trans), len(work.places), work.rules) == before:
            break
    return _finish(work, time.monotonic() - started)
