"""Behavioural equivalences of labelled transition systems, with the evidence when they fail.

Three equivalences, from the finest to the coarsest, all blind to :data:`~petriflow.check.TAU`
steps in their own way: :func:`branching_bisimilar` (van Glabbeek and Weijland, "Branching
time and abstraction in bisimulation semantics", 1996), :func:`weakly_bisimilar` (Milner,
"Communication and Concurrency", 1989) and :func:`trace_equivalent` (equal sets of visible
traces).  Each compares the initial states of two LTSs, ``left`` and ``right``, and answers
a :class:`~petriflow.check.Result` whose ``property`` names the equivalence:
``"branching-bisimulation"``, ``"weak-bisimulation"`` or ``"trace-equivalence"``.  It is
``INCONCLUSIVE`` when either LTS was cut off by a budget (``LTS.complete`` is false).

When the answer is ``VIOLATED``, ``details`` holds the evidence (``trace`` stays ``None``:
a :class:`~petriflow.check.Trace` is a firing sequence of one net):

``"trace"``
    the visible labels of the shortest distinguishing trace, from the initial states;
``"side"``, ``"label"``
    after the trace minus its last label, the ``side`` (``"left"`` or ``"right"``) can do
    ``label`` and the other side cannot (``label`` may be ``"tau"`` for branching
    bisimulation: an internal step that changes the state's behaviour);
``"explanation"``
    the same in words.

For the two bisimulations the trace is the principal line of the bisimulation game: the
attacker picks a step on one side, the defender answers it on the other, until the attacker
makes a step that cannot be answered.  ``"play"`` lists the attacker's steps as
``(side, label)`` including internal ones, ``"rounds"`` their number, which is the fewest
in which the attacker can force a win whatever the defender answers (every answer is
considered; the trace follows the most resistant one).  ``weakly_bisimilar`` also gives
``"formula"``, a Hennessy-Milner formula (:class:`Diamond`, :class:`Negation`) that the left
initial state satisfies and the right one does not, with weak modalities: ``<a>`` is
``tau* a tau*`` and ``<tau>`` is ``tau*``; it nests as deep as the game is long, so it is
left out past 32 rounds, where printing it would exhaust Python's recursion limit. For
``trace_equivalent`` the ``trace`` is a visible trace of ``side`` and not of the other,
and no shorter one exists.

Algorithms (see :mod:`petriflow.check._bisim` for the references): branching bisimulation
merges internal strongly connected components and refines the partition of the disjoint
union with Groote-Vaandrager stability (inert internal steps), kept incremental in the
manner of Paige and Tarjan; weak bisimulation first divides out branching bisimilarity
(which implies it), saturates with ``tau*``-closures and refines for strong bisimulation;
trace equivalence explores the product of the two subset constructions over
``tau*``-closures breadth-first (Rabin and Scott, 1959), so the first difference it meets
is a shortest one.
"""

from __future__ import annotations

import functools
import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from petriflow.check import _bisim
from petriflow.check._result import Result, Stats, Verdict
from petriflow.check.lts import LTS, TAU

__all__ = [
    "Diamond",
    "Formula",
    "Negation",
    "branching_bisimilar",
    "trace_equivalent",
    "weakly_bisimilar",
]


@dataclass(frozen=True, slots=True)
class Diamond:
    """``<label>(c1 & ... & ck)``: some ``label`` step leads to a state satisfying every conjunct.

    With no conjuncts it reads ``<label>true``.

    >>> str(Diamond("a", (Negation(Diamond("b")),)))
    '<a>!<b>true'
    """

    label: str
    conjuncts: tuple[Formula, ...] = ()

    def __str__(self) -> str:
        if not self.conjuncts:
            return f"<{self.label}>true"
        if len(self.conjuncts) == 1:
            return f"<{self.label}>{self.conjuncts[0]}"
        return f"<{self.label}>(" + " & ".join(str(c) for c in self.conjuncts) + ")"


@dataclass(frozen=True, slots=True)
class Negation:
    """``!operand``: the state does not satisfy ``operand``.

    >>> str(Negation(Diamond("a")))
    '!<a>true'
    """

    operand: Formula

    def __str__(self) -> str:
        return f"!{self.operand}"


Formula = Diamond | Negation
"""A Hennessy-Milner formula: diamonds, conjunctions under them, and negations."""

_SIDES = (_bisim.LEFT, _bisim.RIGHT)
_FORMULA_MAX_ROUNDS = 32


def _other(side: str) -> str:
    return _SIDES[1 - _SIDES.index(side)]


def _incomplete(prop: str, a: LTS, b: LTS, started: float, method: str) -> Result | None:
    for side, lts in zip(_SIDES, (a, b), strict=True):
        if not lts.complete:
            return Result(
                prop,
                Verdict.INCONCLUSIVE,
                _stats(a, b, started, method),
                reason=f"the {side} LTS is incomplete ({lts.reason or 'cut off by a budget'})",
            )
    return None


def _stats(a: LTS, b: LTS, started: float, method: str) -> Stats:
    return Stats(
        states=a.n_states + b.n_states,
        edges=a.n_transitions + b.n_transitions,
        seconds=time.perf_counter() - started,
        method=method,
    )


def _joint_labels(a: LTS, b: LTS) -> tuple[tuple[str, ...], np.ndarray]:
    """One label table for both, and ``b``'s label indices in it."""
    table = dict.fromkeys(a.labels)
    table.update(dict.fromkeys(b.labels))
    names = tuple(table)
    index = {name: i for i, name in enumerate(names)}
    remap = np.array([index[name] for name in b.labels], dtype=np.int64)
    return names, remap[b.label]


def _union(a: LTS, b: LTS) -> tuple[tuple[str, ...], int, np.ndarray, np.ndarray, np.ndarray]:
    names, b_label = _joint_labels(a, b)
    n, src, lab, dst = _bisim.union(
        (a.n_states, a.src, a.label, a.dst), (b.n_states, b.src, b_label, b.dst)
    )
    return names, n, src, lab, dst


def _describe(trace: tuple[str, ...]) -> str:
    return "·".join(trace) if trace else "the start"


def _bisimulation_evidence(
    partition: _bisim.Partition,
    start: tuple[int, int],
    names: tuple[str, ...],
) -> tuple[dict[str, object], _bisim.Strategy]:
    strategy = _bisim.solve_game(functools.cache(partition.moves), start)
    line = strategy.play(start)
    play = tuple((move.side, names[move.label]) for _, move in line)
    trace = tuple(label for _, label in play if label != TAU)
    side, label = play[-1]
    steps = "; ".join(
        f"the {s} side does {lab}, the {_other(s)} side answers" for s, lab in play[:-1]
    )
    if label == TAU:
        final = (
            f"the {side} side can take an internal step that changes what it can do, "
            f"and the {_other(side)} side cannot match it"
        )
    else:
        final = f"the {side} side can do {label} and the {_other(side)} side cannot"
    explanation = (
        f"after {_describe(trace[:-1] if label != TAU else trace)}, {final}"
        + (f" (the game: {steps})" if steps else "")
    )
    details: dict[str, object] = {
        "trace": trace,
        "side": side,
        "label": label,
        "play": play,
        "rounds": len(play),
        "explanation": explanation,
    }
    return details, strategy


def _formula(strategy: _bisim.Strategy, start: tuple[int, int], names: tuple[str, ...]) -> Formula:
    """The formula of the winning strategy: true at the left block of a pair, false at the right."""
    needed: set[tuple[int, int]] = set()
    stack = [start]
    while stack:
        pair = stack.pop()
        if pair not in needed:
            needed.add(pair)
            stack.extend(strategy.best[pair].responses)
    built: dict[tuple[int, int], Formula] = {}
    # Responses win in fewer rounds than their pair, so build in order of rounds.
    for pair in sorted(needed, key=lambda p: strategy.rounds[p]):
        move = strategy.best[pair]
        label = names[move.label]
        if move.side == _bisim.LEFT:
            built[pair] = Diamond(label, tuple(built[r] for r in move.responses))
        else:
            built[pair] = Negation(
                Diamond(label, tuple(Negation(built[r]) for r in move.responses))
            )
    return built[start]


def branching_bisimilar(left: LTS, right: LTS) -> Result:
    """Whether the initial states of ``left`` and ``right`` are branching bisimilar.

    See the module documentation for the evidence in ``details`` when they are not.

    >>> ab_ac = LTS.from_transitions([(0, "a", 1), (1, "b", 2), (0, "a", 3), (3, "c", 4)])
    >>> a_bc = LTS.from_transitions([(0, "a", 1), (1, "b", 2), (1, "c", 3)])
    >>> result = branching_bisimilar(a_bc, ab_ac)
    >>> result.violated, result.details["trace"], result.details["side"]
    (True, ('a', 'c'), 'left')
    >>> branching_bisimilar(a_bc, LTS.from_transitions([(0, TAU, 1), (1, "a", 2),
    ...                                                 (2, "b", 3), (2, "c", 4)])).holds
    True
    """
    prop = "branching-bisimulation"
    method = "partition-refinement:branching"
    started = time.perf_counter()
    cut = _incomplete(prop, left, right, started, method)
    if cut is not None:
        return cut
    names, sccs, _, partition = _branching(left, right)
    block = np.asarray(partition.block, dtype=np.int64)[sccs]
    return _bisimulation_answer(prop, left, right, partition, block, names, started, method)


def _branching(left: LTS, right: LTS) -> tuple[tuple[str, ...], np.ndarray,
                                               tuple[np.ndarray, np.ndarray, np.ndarray],
                                               _bisim.Partition]:
    """Both LTSs as one, their tau-cycles divided out and refined to branching
    bisimilarity: the label names, each state's tau-SCC, the quotient's arcs (source,
    label, target by SCC) and the partition of the SCCs."""
    names, n, src, lab, dst = _union(left, right)
    sccs = _bisim.tau_sccs(n, src, lab, dst)
    m, _, s, lb, d = _bisim.quotient(sccs, 0, src, lab, dst)
    partition = _bisim.refine(m, s, lb, d, branching=True, n_labels=len(names))
    return names, sccs, (s, lb, d), partition


def _bisimulation_answer(
    prop: str,
    left: LTS,
    right: LTS,
    partition: _bisim.Partition,
    block: np.ndarray,
    names: tuple[str, ...],
    started: float,
    method: str,
    *,
    with_formula: bool = False,
) -> Result:
    start = (int(block[left.initial]), int(block[left.n_states + right.initial]))
    if start[0] == start[1]:
        return Result(prop, Verdict.HOLDS, _stats(left, right, started, method))
    details, strategy = _bisimulation_evidence(partition, start, names)
    if with_formula and strategy.rounds[start] <= _FORMULA_MAX_ROUNDS:
        details["formula"] = _formula(strategy, start, names)
    return Result(prop, Verdict.VIOLATED, _stats(left, right, started, method), details=details)


def weakly_bisimilar(left: LTS, right: LTS) -> Result:
    """Whether the initial states of ``left`` and ``right`` are weakly bisimilar.

    See the module documentation for the evidence in ``details`` when they are not; it
    includes a distinguishing ``"formula"`` when the game is short enough.

    >>> left = LTS.from_transitions([(0, "a", 1), (1, TAU, 2), (1, "c", 3), (2, "b", 4),
    ...                              (0, "a", 5), (5, "b", 6)])
    >>> right = LTS.from_transitions([(0, "a", 1), (1, TAU, 2), (1, "c", 3), (2, "b", 4)])
    >>> weakly_bisimilar(left, right).holds, branching_bisimilar(left, right).holds
    (True, False)
    >>> result = weakly_bisimilar(right, LTS.from_transitions([(0, "a", 1), (1, "b", 2)]))
    >>> result.details["trace"], str(result.details["formula"])
    (('a', 'c'), '<a><c>true')
    """
    prop = "weak-bisimulation"
    method = "saturation+partition-refinement:strong"
    started = time.perf_counter()
    cut = _incomplete(prop, left, right, started, method)
    if cut is not None:
        return cut
    # Branching bisimilar states are weakly bisimilar: dividing them out first keeps the
    # saturation (up to quadratic in the states) small.
    names, sccs, (s, lb, d), branching = _branching(left, right)
    groups = np.asarray(branching.block, dtype=np.int64)
    k, _, s, lb, d = _bisim.quotient(groups, 0, s, lb, d)
    s, lb, d = _bisim.saturate(k, s, lb, d)
    partition = _bisim.refine(k, s, lb, d, branching=False, n_labels=len(names))
    block = np.asarray(partition.block, dtype=np.int64)[groups[sccs]]
    return _bisimulation_answer(
        prop, left, right, partition, block, names, started, method, with_formula=True
    )


_SubsetPair = tuple[frozenset[int], frozenset[int]]


class _Subsets:
    """The subset construction over ``tau*``-closures of one LTS, built on demand."""

    def __init__(self, lts: LTS, label: np.ndarray) -> None:
        self._ptr, (self._lab, self._dst) = _bisim.csr(lts.n_states, lts.src, label, lts.dst)
        self._closure: dict[int, frozenset[int]] = {}

    def closure(self, state: int) -> frozenset[int]:
        found = self._closure.get(state)
        if found is None:
            seen = {state}
            stack = [state]
            while stack:
                s = stack.pop()
                for i in range(self._ptr[s], self._ptr[s + 1]):
                    t = self._dst[i]
                    if self._lab[i] == 0 and t not in seen:
                        seen.add(t)
                        stack.append(t)
            found = self._closure[state] = frozenset(seen)
        return found

    def steps(self, subset: frozenset[int]) -> dict[int, frozenset[int]]:
        """Visible label to the closed subset it leads to."""
        targets: dict[int, set[int]] = {}
        for s in subset:
            for i in range(self._ptr[s], self._ptr[s + 1]):
                a = self._lab[i]
                if a:
                    targets.setdefault(a, set()).update(self.closure(self._dst[i]))
        return {a: frozenset(t) for a, t in targets.items()}


def trace_equivalent(left: LTS, right: LTS) -> Result:
    """Whether ``left`` and ``right`` have the same visible traces (``tau`` steps unseen).

    When they do not, ``details["trace"]`` is a shortest trace of one side (``"side"``)
    that the other cannot perform.

    >>> ab_ac = LTS.from_transitions([(0, "a", 1), (1, "b", 2), (0, "a", 3), (3, "c", 4)])
    >>> a_bc = LTS.from_transitions([(0, "a", 1), (1, "b", 2), (1, "c", 3)])
    >>> trace_equivalent(ab_ac, a_bc).holds
    True
    >>> result = trace_equivalent(a_bc, LTS.from_transitions([(0, "a", 1), (1, "b", 2)]))
    >>> result.details["trace"], result.details["side"]
    (('a', 'c'), 'left')
    """
    prop = "trace-equivalence"
    started = time.perf_counter()
    method = "subset-construction:product-bfs"
    cut = _incomplete(prop, left, right, started, method)
    if cut is not None:
        return cut
    names, right_label = _joint_labels(left, right)
    sides = (_Subsets(left, left.label), _Subsets(right, right_label))
    start = (sides[0].closure(left.initial), sides[1].closure(right.initial))
    parent: dict[_SubsetPair, tuple[_SubsetPair, int] | None] = {start: None}
    queue = deque([start])
    while queue:
        pair = queue.popleft()
        moves = [sides[i].steps(pair[i]) for i in range(2)]
        for a in sorted(set(moves[0]) | set(moves[1]), key=names.__getitem__):
            nxt = (moves[0].get(a, frozenset()), moves[1].get(a, frozenset()))
            if not nxt[0] or not nxt[1]:
                labels = [a]
                back = parent[pair]
                while back is not None:
                    previous, step = back
                    labels.append(step)
                    back = parent[previous]
                trace = tuple(names[x] for x in reversed(labels))
                side = _SIDES[0] if nxt[0] else _SIDES[1]
                details: dict[str, object] = {
                    "trace": trace,
                    "side": side,
                    "label": names[a],
                    "explanation": (
                        f"the {side} side can do {_describe(trace)}, "
                        f"the {_other(side)} side cannot"
                    ),
                }
                return Result(
                    prop, Verdict.VIOLATED, _stats(left, right, started, method), details=details
                )
            if nxt not in parent:
                parent[nxt] = (pair, a)
                queue.append(nxt)
    return Result(prop, Verdict.HOLDS, _stats(left, right, started, method))
