"""Linear-algebraic proofs over the state equation, each a few small z3 queries.

Every reachable marking ``m`` solves the state equation ``m = m0 + C · x`` for the integer
firing counts ``x >= 0`` (read arcs leave no trace in ``C``).  Two consequences are decided
here without exploring anything (Silva, Teruel, Colom, "Linear algebraic and linear
programming techniques for the analysis of place/transition net systems", *Lectures on
Petri Nets I*, LNCS 1491, 1998):

- **No dead marking solves the equation**: then no reachable marking is dead.  A marking is
  dead when each transition lacks tokens on one place it needs (``max(pre, read)``).  The
  test is one integer query; it is sufficient only, since a solution need not be a firing
  sequence (it fails on nets whose spurious solutions are dead).  It needs neither an
  ordinary net nor the siphon-trap property, so it proves nets the siphon-trap test cannot
  (the robot examples' activity flow graphs, whose events interleave into tens of thousands
  of markings).
- **Safety from place invariants, one place at a time**: a place invariant ``y >= 0`` with
  ``y · C = 0`` and ``y_p > 0`` bounds ``m(p) <= (y · m0) / y_p``.  Instead of the whole
  minimal-support basis (the Farkas table, which grows to hundreds of rows on compiled
  graphs), one rational query per place asks for an invariant with ``y_p = 1`` and
  ``y · m0 < 2``; the one found bounds every place ``q`` with ``y · m0 < 2 y_q`` as well,
  and those are not asked again.  The query is solvable exactly when some invariant bounds
  ``p`` by 1, so this decides what the basis decides.  A place on no such invariant is
  asked of the state equation: no solution with two tokens on it bounds it as well.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from fractions import Fraction

import z3

from petriflow.check._result import Result, Stats, Verdict
from petriflow.nets import Net

__all__ = [
    "find_bounding_invariants",
    "find_unsafe_candidates",
    "prove_deadlock_free_by_state_equation",
]


def _solver(timeout: float | None, started: float) -> z3.Solver | None:
    """A solver with what is left of ``timeout`` seconds, or ``None`` when nothing is."""
    solver = z3.Solver()
    if timeout is not None:
        left = timeout - (time.monotonic() - started)
        if left <= 0:
            return None
        solver.set("timeout", max(1, int(left * 1000)))
    return solver


def prove_deadlock_free_by_state_equation(
    net: Net, *, timeout: float | None = 10.0
) -> Result | None:
    """A proof that no dead marking is reachable because none solves the state equation.

    Returns the proof (method ``"structural:state-equation"``), or ``None`` when some
    solution of ``m = m0 + C · x`` (integers ``x >= 0``) is dead, or z3 gives no answer
    within ``timeout`` seconds.  Like :func:`~petriflow.check.prove_deadlock_free`, the
    proof rules out every dead marking, terminal ones included.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
    ...                     post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    >>> prove_deadlock_free_by_state_equation(net).stats.method
    'structural:state-equation'
    >>> stuck = Net.from_arcs(pre={"go": ["idle"]}, post={"go": ["done"]}, initial={"idle": 1})
    >>> prove_deadlock_free_by_state_equation(stuck) is None
    True
    """
    started = time.monotonic()
    solver = _solver(timeout, started)
    if solver is None:
        return None
    marking = _state_equation(net, solver)
    for t in range(len(net.transitions)):
        need = dict(net.pre[t])
        for p, w in net.read[t]:
            need[p] = max(need.get(p, 0), w)
        # A transition that needs nothing is always enabled: Or() is false, nothing is dead.
        solver.add(z3.Or(*(marking[p] < w for p, w in need.items())))
    if solver.check() != z3.unsat:
        return None
    stats = Stats(seconds=time.monotonic() - started, method="structural:state-equation")
    return Result("deadlock", Verdict.HOLDS, stats,
                  reason="no solution of the state equation is a dead marking, so no "
                         "reachable marking is dead")


def find_bounding_invariants(
    net: Net, *, timeout: float | None = 30.0
) -> tuple[tuple[int, ...], ...] | None:
    """Place invariants that together bound every place of ``net`` by one token.

    Each is a weight per place (in the net's place order, integers, ``y · C = 0``); every
    place ``p`` has one among them with ``y · m0 < 2 · y_p``.  ``None`` when some place is
    on no such invariant (it may still be safe: invariants forget the order of firings),
    or z3 gives no answer within ``timeout`` seconds.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"go": ["idle"], "back": ["busy"]},
    ...                     post={"go": ["busy"], "back": ["idle"]}, initial={"idle": 1})
    >>> find_bounding_invariants(net)
    ((1, 1),)
    >>> find_bounding_invariants(net.with_initial({"idle": 2})) is None
    True
    """
    cover = _cover(net, timeout, time.monotonic())
    if cover is None or cover[1]:
        return None
    return cover[0]


def find_unsafe_candidates(net: Net, *, timeout: float | None = 30.0) -> tuple[int, ...] | None:
    """The places of ``net`` that no proof here bounds by one token (``()``: the net is
    1-safe), or ``None`` when z3 gives no answer within ``timeout`` seconds.

    Place invariants bound most places of a compiled graph (:func:`find_bounding_invariants`);
    each place left is asked of the state equation: no solution of ``m = m0 + C · x``
    (integers ``x >= 0``) with ``m(p) >= 2`` bounds ``p`` too.  That covers places whose
    tokens are not conserved but come from a transition that can fire only once, as the
    one-shot init event of an activity flow graph.

    Examples
    --------
    A one-shot event whose token is consumed for good lies on no invariant:

    >>> once = Net.from_arcs(pre={"fire": ["ready"], "take": ["sent"]},
    ...                      post={"fire": ["sent"]}, initial={"ready": 1})
    >>> find_bounding_invariants(once) is None, find_unsafe_candidates(once)
    (True, ())
    """
    started = time.monotonic()
    cover = _cover(net, timeout, started)
    if cover is None:
        return None
    uncovered = cover[1]
    if not uncovered:
        return ()
    solver = _solver(timeout, started)
    if solver is None:
        return None
    marking = _state_equation(net, solver)
    left = []
    for p in uncovered:
        solver.push()
        solver.add(marking[p] >= 2)
        answer = solver.check()
        solver.pop()
        if answer == z3.unknown:
            return None
        if answer == z3.sat:
            left.append(p)
    return tuple(left)


def _state_equation(net: Net, solver: z3.Solver) -> list[z3.ArithRef]:
    """Add ``m = m0 + C · x >= 0`` with integers ``x >= 0`` to ``solver``; ``m`` per place."""
    x = [z3.Int(f"x{t}") for t in range(len(net.transitions))]
    solver.add(*(v >= 0 for v in x))
    marking = []
    for p, row in enumerate(net.incidence.tolist()):
        terms = [c * v for c, v in zip(row, x, strict=True) if c]
        m = net.initial[p] + z3.Sum(*terms) if terms else z3.IntVal(net.initial[p])
        solver.add(m >= 0)
        marking.append(m)
    return marking


def _cover(net: Net, timeout: float | None, started: float,
           ) -> tuple[tuple[tuple[int, ...], ...], tuple[int, ...]] | None:
    """Invariants bounding places by one token, and the places on none of them; ``None``
    when the time is up."""
    solver = _solver(timeout, started)
    if solver is None:
        return None
    places = range(len(net.places))
    names, y = real_variables(len(net.places))
    solver.add(*(v >= 0 for v in y))
    for column in net.incidence.T.tolist():
        terms = [c * v for c, v in zip(column, y, strict=True) if c]
        if terms:
            solver.add(z3.Sum(*terms) == 0)
    marked = [net.initial[p] * y[p] for p in places if net.initial[p]]
    solver.add((z3.Sum(*marked) if marked else z3.RealVal(0)) < 2)
    found: list[tuple[int, ...]] = []
    covered: set[int] = set()
    uncovered: list[int] = []
    for p in places:
        if p in covered:
            continue
        if timeout is not None:
            left = timeout - (time.monotonic() - started)
            if left <= 0:
                return None
            solver.set("timeout", max(1, int(left * 1000)))
        solver.push()
        solver.add(y[p] == 1)
        answer = solver.check()
        model = solver.model() if answer == z3.sat else None
        solver.pop()
        if answer == z3.unknown:
            return None
        if model is None:
            uncovered.append(p)
            continue
        weights = weights_of(model, names)
        scale = math.lcm(*(w.denominator for w in weights))
        invariant = tuple(int(w * scale) for w in weights)
        total = sum(a * b for a, b in zip(invariant, net.initial, strict=True))
        bounded = {q for q in places if total < 2 * invariant[q]}
        if p not in bounded:
            raise AssertionError(f"z3's invariant for place {net.places[p].name!r} does not "
                                 f"bound it by one token")
        covered |= bounded
        found.append(invariant)
    return tuple(found), tuple(uncovered)


def real_variables(count: int) -> tuple[list[str], list[z3.ArithRef]]:
    """``count`` real z3 variables ``y0``, ``y1``, ... with their names (which
    :func:`weights_of` reads the model by)."""
    names = [f"y{p}" for p in range(count)]
    return names, [z3.Real(name) for name in names]


def weights_of(model: z3.ModelRef, names: Sequence[str]) -> list[Fraction]:
    """The rationals ``model`` gives the real variables ``names`` (0 for one it leaves
    free, as model completion would).  Read from the model's assignments in one pass and
    parsed from their numerals: evaluating each variable and asking for numerator and
    denominator took 12 z3 calls a weight, most of PATSY's 1-safety proof."""
    given = {d.name(): model[d] for d in model.decls()}
    weights = []
    for name in names:
        value = given.get(name)
        if value is None:
            weights.append(Fraction(0))
            continue
        if not isinstance(value, z3.RatNumRef):
            raise AssertionError(f"z3 gave {value!r} for the rational weight {name}")
        weights.append(Fraction(value.as_string()))
    return weights
