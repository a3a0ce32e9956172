"""Structural analysis: invariants, siphons and traps, the state equation.

These answers come from the net's structure and the initial marking alone; nothing is
explored.  A structural proof that a property holds is sound; where a structural test
fails, it says nothing, and the checker falls back to exploring.

- **Invariants** (Murata 1989, section VI): a *place invariant* is ``y >= 0``, ``y != 0``
  with ``y · C = 0``, so ``y · m = y · m0`` in every reachable ``m``; a *transition
  invariant* is ``x >= 0``, ``x != 0`` with ``C · x = 0``.  The bases returned are the
  minimal-support invariants, computed exactly over the integers with the Farkas algorithm
  (J. Martínez, M. Silva, 1982); every semi-positive invariant is a non-negative rational
  combination of them.
- **Siphons and traps** (Desel, Esparza, *Free Choice Petri Nets*, 1995, chapter 4): a
  siphon ``D`` has ``•D ⊆ D•`` (once empty, it stays empty), a trap ``Q`` has
  ``Q• ⊆ •Q`` (once marked, it stays marked in an ordinary net).  The search for a siphon
  without an initially marked trap is one z3 query (below); siphons are not enumerated.
- **The state equation**: a reachable ``m`` solves ``m = m0 + C · x`` for some integer
  ``x >= 0`` (the firing counts), so infeasibility proves ``m`` unreachable.

**Read arcs** count as their expansion into a self-loop (as in
:mod:`petriflow.nets.structure`): a read arc ``(p, t)`` puts ``p`` into both ``•t`` and
``t•``, unless ``t`` also consumes at least as many tokens from ``p`` as it reads (then
consuming already tests for them).  The expansion has the same firing sequences and
markings as the net, so every theorem about the expanded net holds for the net.  The
incidence matrix ``C`` ignores read arcs either way.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence

import z3

from petriflow.check._linear import find_unsafe_candidates
from petriflow.check._result import Result, Stats, Verdict
from petriflow.errors import CheckError
from petriflow.nets import Marking, Net
from petriflow.nets.structure import is_extended_free_choice

__all__ = [
    "check_unreachable",
    "find_siphon_without_marked_trap",
    "has_siphon_trap_property",
    "is_unreachable_by_state_equation",
    "place_invariants",
    "prove_deadlock_free",
    "prove_live",
    "prove_safe",
    "transition_invariants",
]


_Row = tuple[list[int], list[int], int]


def _growth(rows: Sequence[_Row], j: int) -> int:
    positive = sum(1 for c, _, _ in rows if c[j] > 0)
    negative = sum(1 for c, _, _ in rows if c[j] < 0)
    return positive * negative - positive - negative


def _any(terms: Sequence[z3.BoolRef]) -> z3.BoolRef:
    return z3.Or(*terms) if terms else z3.BoolVal(False)


def _all(terms: Sequence[z3.BoolRef]) -> z3.BoolRef:
    return z3.And(*terms) if terms else z3.BoolVal(True)


def _farkas(
    matrix: Sequence[Sequence[int]], max_rows: int, what: str
) -> tuple[tuple[int, ...], ...]:
    """Minimal-support ``y >= 0, y != 0`` with ``y · matrix = 0`` (rows of ``matrix``)."""
    n_rows = len(matrix)
    n_cols = len(matrix[0]) if n_rows else 0
    # A row is (remaining coefficients, y, support of y as a bitmask).
    rows: list[_Row] = [(list(map(int, matrix[i])), [int(i == j) for j in range(n_rows)], 1 << i)
            for i in range(n_rows)]
    columns = list(range(n_cols))
    while columns:
        # Eliminating the column with the fewest new rows first keeps the table small.
        j = min(columns, key=lambda j: _growth(rows, j))
        columns.remove(j)
        kept = [r for r in rows if r[0][j] == 0]
        positive = [r for r in rows if r[0][j] > 0]
        negative = [r for r in rows if r[0][j] < 0]
        for cp, yp, sp in positive:
            for cn, yn, sn in negative:
                a, b = -cn[j], cp[j]
                c = [a * u + b * v for u, v in zip(cp, cn, strict=True)]
                y = [a * u + b * v for u, v in zip(yp, yn, strict=True)]
                g = math.gcd(*c, *y)
                kept.append(([u // g for u in c], [v // g for v in y], sp | sn))
        kept.sort(key=lambda r: r[2].bit_count())
        minimal: list[_Row] = []
        for row in kept:
            if not any(s & row[2] == s for _, _, s in minimal):
                minimal.append(row)
        if len(minimal) > max_rows:
            raise CheckError(f"{what}: the Farkas table grew beyond max_rows={max_rows} rows; "
                             f"raise max_rows or use the explorer instead")
        rows = minimal
    return tuple(sorted(tuple(y) for _, y, _ in rows))


def place_invariants(net: Net, *, max_rows: int = 20_000) -> tuple[tuple[int, ...], ...]:
    """The minimal-support semi-positive place invariants of ``net``.

    Each is a weight per place (in the net's place order) with ``y · C = 0``: the weighted
    token sum ``y · m`` is the same in every reachable marking.  Raises
    :class:`~petriflow.errors.CheckError` when the computation needs more than
    ``max_rows`` intermediate rows (the number of invariants can grow exponentially).

    >>> net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
    ...                     post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    >>> place_invariants(net)
    ((1, 1),)
    """
    return _farkas(net.incidence.tolist(), max_rows, f"place invariants of net {net.name!r}")


def transition_invariants(net: Net, *, max_rows: int = 20_000) -> tuple[tuple[int, ...], ...]:
    """The minimal-support semi-positive transition invariants of ``net``.

    Each is a count per transition (in the net's transition order) with ``C · x = 0``:
    firing the transitions that often, in an order the net allows, leaves the marking
    unchanged.

    >>> net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
    ...                     post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    >>> transition_invariants(net)
    ((1, 1),)
    """
    return _farkas(net.incidence.T.tolist(), max_rows,
                   f"transition invariants of net {net.name!r}")


def _flow(net: Net) -> tuple[list[set[int]], list[set[int]]]:
    """``•t`` and ``t•`` per transition, read arcs expanded into self-loops."""
    inputs, outputs = [], []
    for t in range(len(net.transitions)):
        consumed = dict(net.pre[t])
        loops = {p for p, w in net.read[t] if w > consumed.get(p, 0)}
        inputs.append(set(consumed) | loops)
        outputs.append({p for p, _ in net.post[t]} | loops)
    return inputs, outputs


def find_siphon_without_marked_trap(net: Net) -> frozenset[str] | None:
    """A non-empty siphon that contains no initially marked trap, or ``None``.

    One z3 query decides it.  Variables ``d_p`` choose the siphon ``D``.  Every initially
    marked place of ``D`` must be *removed* by the procedure that shrinks ``D`` to its
    largest trap: ``p`` is removed through a transition ``t ∈ p•`` all of whose output
    places are outside ``D`` or removed earlier (an integer rank orders the removals).  If
    some trap ``Q ⊆ D`` held a removed place, the one of least rank would be removed
    through a ``t`` with ``t ∈ Q•`` and so, ``Q`` being a trap, an output in ``Q`` of lower
    rank: a contradiction.  So the largest trap in ``D`` holds no initial token, and
    conversely the shrinking procedure's rounds give ranks whenever it does not.

    >>> net = Net.from_arcs(pre={"a": ["p"]}, post={"a": ["q"]}, initial={"p": 1})
    >>> sorted(find_siphon_without_marked_trap(net))
    ['p']
    """
    return _siphon_query(net, None)[1]


def _siphon_query(net: Net, timeout: float | None) -> tuple[str, frozenset[str] | None]:
    """z3's answer (``"sat"``: a siphon without a marked trap, ``"unsat"``: none,
    ``"unknown"``: no answer within ``timeout`` seconds) and the siphon found."""
    inputs, outputs = _flow(net)
    n_p = len(net.places)
    d = [z3.Bool(f"d{p}") for p in range(n_p)]
    removed = [z3.Bool(f"r{p}") for p in range(n_p)]
    rank = [z3.Int(f"k{p}") for p in range(n_p)]
    consumers: list[list[int]] = [[] for _ in range(n_p)]
    for t, places in enumerate(inputs):
        for p in places:
            consumers[p].append(t)
    solver = z3.Solver()
    if timeout is not None:
        solver.set("timeout", max(1, int(timeout * 1000)))
    solver.add(_any(d))
    for t in range(len(net.transitions)):
        feeds = _any([d[q] for q in inputs[t]])
        for p in outputs[t]:
            solver.add(z3.Implies(d[p], feeds))
    for p in range(n_p):
        ways = [
            _all([z3.Or(z3.Not(d[q]), z3.And(removed[q], rank[q] < rank[p]))
                  for q in outputs[t]])
            for t in consumers[p]
        ]
        solver.add(z3.Implies(removed[p], z3.And(d[p], _any(ways))))
        if net.initial[p]:
            solver.add(z3.Implies(d[p], removed[p]))
    answer = solver.check()
    if answer != z3.sat:
        return ("unsat" if answer == z3.unsat else "unknown"), None
    model = solver.model()
    return "sat", frozenset(net.places[p].name for p in range(n_p)
                            if z3.is_true(model.eval(d[p], model_completion=True)))


def has_siphon_trap_property(net: Net) -> bool:
    """Whether every non-empty siphon of ``net`` contains an initially marked trap.

    >>> net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
    ...                     post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    >>> has_siphon_trap_property(net)
    True
    """
    return find_siphon_without_marked_trap(net) is None


def prove_deadlock_free(net: Net, *, timeout: float | None = None) -> Result | None:
    """A structural proof that no dead marking is reachable, or ``None`` where none applies.

    ``timeout`` bounds the one z3 query (seconds; ``None``: no bound); no answer within it
    gives ``None`` as well.

    The criterion: ``net`` is ordinary, has a transition, and has the siphon-trap property.
    Why it proves deadlock freedom (Commoner's argument, read arcs expanded as above): let
    ``M`` be a reachable dead marking and ``D`` its empty places.  ``D`` is not empty, for
    otherwise the first transition would be enabled (an ordinary net needs one token per
    input place).  ``D`` is a siphon: a transition with an output in ``D`` is dead at
    ``M``, so one of its input places (consumed or read) is empty, that is in ``D``.  By
    the property ``D`` contains a trap ``Q`` marked at ``m0``; a transition that takes a
    token from ``Q`` puts one back into ``Q`` (a self-loop keeps its own), so ``Q`` stays
    marked and ``M`` cannot empty it, a contradiction.  Arc weights break the first step
    (a place can hold tokens yet too few), so weighted nets get ``None``.

    The proof rules out every dead marking, terminal ones included.

    >>> net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
    ...                     post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    >>> result = prove_deadlock_free(net)
    >>> result.verdict, result.stats.method
    (Verdict.HOLDS, 'structural:siphon-trap')
    """
    if not net.is_ordinary or not net.transitions:
        return None
    started = time.monotonic()
    if _siphon_query(net, timeout)[0] != "unsat":
        return None
    stats = Stats(seconds=time.monotonic() - started, method="structural:siphon-trap")
    return Result("deadlock", Verdict.HOLDS, stats,
                  reason="every siphon contains an initially marked trap, so no reachable "
                         "marking is dead")


def prove_live(net: Net) -> Result | None:
    """A structural proof that every transition is live, or ``None`` where none applies.

    Commoner's theorem (Desel, Esparza 1995, theorem 4.21): an (extended) free-choice
    system, ordinary and with ``p1• ∩ p2• ≠ ∅ ⇒ p1• = p2•``, is live exactly when every
    non-empty siphon contains an initially marked trap.  Read arcs count as self-loops for
    both the class and the siphons (:mod:`petriflow.nets.structure` does the same); the
    expanded net has the same reachable markings and firings, so it is live exactly when
    the net is.  Live transitions can always fire again, so none is dead.  Other nets get
    ``None`` (for them the property is sufficient only for deadlock freedom).

    >>> net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
    ...                     post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    >>> prove_live(net).verdict
    Verdict.HOLDS
    """
    if not is_extended_free_choice(net):
        return None
    started = time.monotonic()
    if not has_siphon_trap_property(net):
        return None
    stats = Stats(seconds=time.monotonic() - started, method="structural:siphon-trap")
    return Result("live", Verdict.HOLDS, stats,
                  reason="an extended free-choice net whose siphons all contain an initially "
                         "marked trap is live (Commoner's theorem): no transition is dead",
                  details={"dead": []})


def prove_safe(net: Net, *, timeout: float | None = 30.0) -> Result | None:
    """A proof from place invariants that ``net`` is 1-safe, or ``None`` where none applies.

    A place invariant ``y`` with ``y_p > 0`` bounds ``m(p) <= (y · m0) / y_p`` in every
    reachable ``m``.  The net is safe when every place has an invariant that bounds it by
    1; :func:`~petriflow.check.find_unsafe_candidates` looks for them one linear query
    per place (the basis of :func:`place_invariants` would find the same bounds, but
    compiled graphs have hundreds of minimal invariants), and asks the state equation of
    a place on none of them.  A place neither bounds, or z3 running out of ``timeout``
    seconds, gives ``None``.

    >>> net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
    ...                     post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    >>> prove_safe(net).reason
    'place invariants (and the state equation) bound every place by 1 token'
    """
    started = time.monotonic()
    if find_unsafe_candidates(net, timeout=timeout) != ():
        return None
    stats = Stats(seconds=time.monotonic() - started, method="structural:invariant")
    return Result("safe", Verdict.HOLDS, stats,
                  reason="place invariants (and the state equation) bound every place by 1 "
                         "token")


def _as_marking(net: Net, marking: Mapping[str, int] | Sequence[int]) -> Marking:
    if isinstance(marking, Mapping):
        return net.marking(marking)
    if len(marking) != len(net.places) or any(
        not isinstance(n, int) or isinstance(n, bool) or n < 0 for n in marking
    ):
        raise CheckError(f"a marking of net {net.name!r} gives {len(net.places)} token counts "
                         f"(ints >= 0), not {tuple(marking)!r}")
    return Marking(marking)


def is_unreachable_by_state_equation(
    net: Net, marking: Mapping[str, int] | Sequence[int], *, timeout: float | None = None
) -> bool:
    """Whether the state equation proves ``marking`` unreachable from ``m0``.

    ``True`` when ``marking = m0 + C · x`` has no integer solution ``x >= 0``; ``False``
    when it has one (or z3 gives up within ``timeout`` seconds): the marking may still be
    unreachable, since the equation forgets the order of firings and the read arcs.

    >>> net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
    ...                     post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    >>> is_unreachable_by_state_equation(net, {"idle": 1, "busy": 1})
    True
    >>> is_unreachable_by_state_equation(net, {"busy": 1})
    False
    """
    target = _as_marking(net, marking)
    x = [z3.Int(f"x{t}") for t in range(len(net.transitions))]
    solver = z3.Solver()
    if timeout is not None:
        solver.set("timeout", max(1, int(timeout * 1000)))
    solver.add(*(v >= 0 for v in x))
    for p, row in enumerate(net.incidence.tolist()):
        flow = z3.Sum(*(c * v for c, v in zip(row, x, strict=True) if c)) if any(row) else 0
        solver.add(flow == target[p] - net.initial[p])
    return bool(solver.check() == z3.unsat)


def check_unreachable(
    net: Net, marking: Mapping[str, int] | Sequence[int], *, timeout: float | None = None
) -> Result:
    """Try to prove ``marking`` unreachable with the state equation.

    Property ``"unreachable"``: holds (method ``"structural:state-equation"``) when the
    state equation is infeasible, inconclusive otherwise.  It never answers "reachable":
    a solution of the equation need not be a firing sequence.

    >>> net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
    ...                     post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    >>> check_unreachable(net, {"idle": 1, "busy": 1}).verdict
    Verdict.HOLDS
    """
    started = time.monotonic()
    proved = is_unreachable_by_state_equation(net, marking, timeout=timeout)
    stats = Stats(seconds=time.monotonic() - started, method="structural:state-equation")
    if proved:
        return Result("unreachable", Verdict.HOLDS, stats,
                      reason="m = m0 + C·x has no integer solution x >= 0")
    return Result("unreachable", Verdict.INCONCLUSIVE, stats,
                  reason="the state equation has a solution; it cannot decide reachability")
