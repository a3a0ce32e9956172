"""Structural place bounds: a positive place sub-invariant bounds every place of a net.

If some ``y > 0`` (one weight per place, all positive) has ``y · C <= 0`` for the incidence
matrix ``C``, no firing raises ``y · m``, so every reachable marking has
``m(p) <= (y · m0) / y_p`` on every place ``p``: the net is *structurally bounded* (Silva,
Teruel, Colom, "Linear algebraic and linear programming techniques for the analysis of
place/transition net systems", *Lectures on Petri Nets I*, LNCS 1491, 1998).  The explorer
uses such bounds twice: a bounded net needs no covering (unboundedness) test, and its
markings pack into a few bits per place.

The weights are found by one linear query over the rationals (z3, exact arithmetic, so a
bound found is a proof); where the single ``y`` leaves the packed marking wider than one
64-bit word, a query per place minimises ``y · m0`` with ``y_p = 1``, within a small time
budget, to tighten the bounds.
"""

from __future__ import annotations

import time
from fractions import Fraction

import numpy as np

from petriflow.nets import Net

__all__ = ["UNBOUNDED", "may_grow_without_bound", "structural_bounds"]

#: Seconds the per-place tightening may take in all; the single ``y`` stays the answer for
#: the places not reached by then.
_TIGHTEN_SECONDS = 0.5


def structural_bounds(net: Net, *, tighten_above_bits: int = 64) -> tuple[int, ...] | None:
    """Per place, an upper bound on its tokens in every reachable marking, or ``None``.

    ``None`` means no positive ``y`` with ``y · C <= 0`` exists (the net may still be
    bounded; only not for this reason).  When the bounds need more than
    ``tighten_above_bits`` bits in all, each is tightened by its own query.

    >>> cycle = Net.from_arcs(pre={"go": {"a": 2}, "back": ["b"]},
    ...                       post={"go": ["b"], "back": {"a": 2}}, initial={"a": 4})
    >>> structural_bounds(cycle)
    (4, 2)
    >>> grow = Net.from_arcs(pre={"t": ["p"]}, post={"t": {"p": 2}}, initial={"p": 1})
    >>> structural_bounds(grow) is None
    True
    """
    n_places = len(net.places)
    if n_places == 0:
        return ()
    incidence = np.asarray(net.incidence, dtype=np.int64)
    initial = [int(n) for n in net.initial]
    # Most nets that are bounded at all conserve their token count: no query needed.
    if (incidence.sum(axis=0) <= 0).all():
        total = sum(initial)
        bounds = [total] * n_places
    else:
        weights = _positive_subinvariant(incidence)
        if weights is None:
            return None
        bounds = _bounds_from(weights, initial)
    if sum(_bits(b) for b in bounds) > tighten_above_bits:
        bounds = _tightened(incidence, initial, bounds)
    return tuple(bounds)


#: The reason a search gives when a marking it reached strictly covers one of its ancestors
#: on the path that reached it: the firings between them can repeat for ever, each time
#: adding tokens (Karp and Miller, 1969), so the net is unbounded.
UNBOUNDED = "unbounded: a marking strictly covers an ancestor"


def may_grow_without_bound(net: Net) -> bool:
    """Whether no positive place sub-invariant bounds ``net`` (one exact query, no
    tightening): a search on token counts then needs a covering test to be sure to end.

    >>> may_grow_without_bound(Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p", "q"]},
    ...                                      initial={"p": 1}))
    True
    """
    return structural_bounds(net, tighten_above_bits=1 << 62) is None


def _bits(bound: int) -> int:
    return max(1, bound.bit_length())


def _bounds_from(weights: list[Fraction], initial: list[int]) -> list[int]:
    total = sum((w * m for w, m in zip(weights, initial, strict=True)), Fraction(0))
    return [int(total // w) for w in weights]


def _positive_subinvariant(incidence: np.ndarray) -> list[Fraction] | None:
    import z3

    from petriflow.check._linear import real_variables, weights_of

    n_places, n_transitions = incidence.shape
    names, y = real_variables(n_places)
    solver = z3.Solver()
    solver.add(*(v >= 1 for v in y))
    for t in range(n_transitions):
        terms = [int(incidence[p, t]) * y[p] for p in range(n_places) if incidence[p, t]]
        if terms:
            solver.add(z3.Sum(terms) <= 0)
    if solver.check() != z3.sat:
        return None
    model = solver.model()
    return weights_of(model, names)


def _tightened(incidence: np.ndarray, initial: list[int], bounds: list[int]) -> list[int]:
    """Each place's bound from the sub-invariant ``y >= 0`` with ``y_p = 1`` minimising
    ``y · m0``; the ``y`` found for one place bounds every place it weighs, so a place
    already bounded by one token is not asked (stops after ``_TIGHTEN_SECONDS``)."""
    import z3

    from petriflow.check._linear import real_variables, weights_of

    n_places, n_transitions = incidence.shape
    started = time.monotonic()
    names, y = real_variables(n_places)
    opt = z3.Optimize()
    opt.add(*(v >= 0 for v in y))
    for t in range(n_transitions):
        terms = [int(incidence[q, t]) * y[q] for q in range(n_places) if incidence[q, t]]
        if terms:
            opt.add(z3.Sum(terms) <= 0)
    goal = z3.Sum([m * y[q] for q, m in enumerate(initial) if m] or [z3.RealVal(0)])
    out = list(bounds)
    for p in range(n_places):
        left = _TIGHTEN_SECONDS - (time.monotonic() - started)
        if left <= 0:
            break
        if out[p] <= 1:
            continue
        opt.push()
        opt.set("timeout", max(1, int(left * 1000)))
        opt.add(y[p] == 1)
        opt.minimize(goal)
        answer = opt.check()
        model = opt.model() if answer == z3.sat else None
        opt.pop()
        if model is None:
            continue
        weights = weights_of(model, names)
        # The model is exact, but check it anyway: a bound is only as good as its proof.
        if any(w < 0 for w in weights) or weights[p] != 1 or any(
            sum(int(incidence[q, t]) * weights[q] for q in range(n_places)) > 0
            for t in range(n_transitions)
        ):
            raise AssertionError(f"z3 returned a weight vector that is no sub-invariant: "
                                 f"{weights}")
        total = sum((w * m for w, m in zip(weights, initial, strict=True)), Fraction(0))
        for q, w in enumerate(weights):
            if w > 0:
                out[q] = min(out[q], int(total // w))
    return out

