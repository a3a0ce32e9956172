"""A reachability graph reduced by partial-order reduction that keeps branching bisimilarity.

Used to compare models (:mod:`petriflow.equiv`), where the compiled nets of activity flow
graphs are dominated by interleavings of internal steps: every node cycles through its
processing whether it holds the activity or not.  In each marking ``m`` the search drops
two kinds of successors and keeps the rest.

**Idle loops.**  An internal transition ``t`` whose firing starts a loop back to ``m`` (at
most ``_LOOP`` internal steps; after each step exactly one transition is enabled that
``m`` does not enable, and it is the next step), each step independent of every other
transition enabled in ``m`` (neither consumes what the other consumes or reads), is
dropped, provided the loop is invisible to the rest of the net while it runs: every
other transition that takes or reads a place the loop changes lacks, in ``m``, a token on
a place that no dropped loop produces.  (Loops failing this are kept, and the others are
checked again, since two loops' half-way markings together may enable a third
transition.)  The markings on a loop are mutually reachable by internal steps, hence
branching bisimilar to ``m``; what they enable besides the loop, ``m`` enables; and a
transition fired half-way leads to a marking that the rest of the loop joins with the
successor ``m`` has by the same transition.  So ``m`` alone answers for the loop.  (A
node that does not hold the activity runs such a loop: its choice has nothing to choose.)

**Singleton stubborn sets.**  Of the rest, one internal ``t`` is fired alone when the
stubborn set grown from it (:mod:`petriflow.check._stubborn`: closed under (D1), whatever
can disable ``t`` or be disabled by it, and (D2), the producers of a scapegoat place of
each disabled member) has no enabled member but ``t``, and its successor passes the
breadth-first cycle proviso (not a marking visited at a depth no greater than ``m``'s).
These are the conditions C0 to C4 of R. Gerth, R. Kuiper, D. Peled and W. Penczek, "A
partial order approach to branching time logic model checking" (Information and
Computation 150, 1999), with the ample set a single invisible transition, under which the
reduced graph is branching bisimilar to the full one.  The scapegoat of a disabled member
is the insufficient place whose producers bring the fewest *enabled* transitions into the
set (then the fewest transitions): an enabled one ends the attempt.

"Internal" is what the caller's ``invisible`` says: transitions of label ``τ`` that change
no place a state property looks at.  The reduced graph is a sub-graph of the full one (its
markings are reachable, its edges real firings) and branching bisimilar to it, which
weak bisimilarity and trace equivalence follow from; it does not preserve divergence, the
number of deadlocks or 1-safety.
"""

from __future__ import annotations

import time
from collections.abc import Collection
from typing import Any

import numpy as np

from petriflow.check._building import GraphBuilder
from petriflow.check._explore import ReachabilityGraph
from petriflow.check._stubborn import _Bits, _bits_of, _check_budget, _Counts, _Engine, _Unsafe
from petriflow.errors import CheckError
from petriflow.nets import Net

__all__ = ["REDUCED", "reduced_graph"]

#: The ``space.method`` of a reduced graph.
REDUCED = "explicit+por(branching)"

#: The longest idle loop recognised (a node's cycle is a handful of steps).
_LOOP = 16
#: Estimated bytes one visited marking costs in the search besides the marking.


def _loop(engine: _Engine[Any], m: Any, enabled: int, invisible: int,
          seed: int) -> int | None:
    """The steps (a bitmask) of the idle loop ``seed`` starts at ``m``, or ``None``."""
    others = enabled & ~(1 << seed)
    at, step, steps = m, seed, 0
    for _ in range(_LOOP):
        if not (invisible >> step & 1) or engine.dependent[step] & others:
            return None
        steps |= 1 << step
        at = engine.fire(at, step)
        if at == m:
            return steps
        new = engine.enabled(at) & ~enabled
        if new.bit_count() != 1:
            return None
        step = new.bit_length() - 1
    return None


def _idle(engine: _Engine[Any], m: Any, enabled: int, invisible: int) -> int:
    """The steps of the idle loops that may be dropped together at ``m``.

    Each loop must be invisible to the rest of the net while it runs: a transition that
    takes or reads a place the loop changes must lack, in ``m``, a token on a place that
    no dropped loop produces (so only a step outside the loops, which the search keeps,
    can enable it).  A loop that fails this is kept, and the others are checked again.
    """
    net = engine.net
    loops = [steps for t in _bits_of(enabled & invisible)
             if (steps := _loop(engine, m, enabled, invisible, t)) is not None]
    while loops:
        dropped = 0
        for steps in loops:
            dropped |= steps
        made = 0
        for t in _bits_of(dropped):
            for p, _ in net.post[t]:
                made |= 1 << p
        kept = []
        for steps in loops:
            changed = {p for t in _bits_of(steps) for p, _ in (*net.pre[t], *net.post[t])}
            touching = 0
            for p in changed:
                touching |= engine.touching[p]
            # the other loops' steps count as outsiders: two loops that share places may
            # stall each other half-way
            if all(engine.short_mask(m, u) & ~made for u in _bits_of(touching & ~steps)):
                kept.append(steps)
        if len(kept) == len(loops):
            return dropped
        loops = kept
    return 0


def _search(engine: _Engine[Any], invisible: int, max_states: int | None,
            timeout: float | None, max_memory: int | None, started: float,
            ) -> ReachabilityGraph:
    deadline = None if timeout is None else started + timeout
    built = GraphBuilder(engine, engine.initial(), max_states, max_memory)
    index, states, depth = built.index, built.states, built.depth
    reason = None
    deadlocks = 0
    head = 0
    while head < len(states) and reason is None:
        if deadline is not None and time.monotonic() > deadline:
            reason = f"timeout={timeout:g} s reached"
            break
        m = states[head]
        enabled = engine.enabled(m)
        deadlocks += not enabled
        chosen = enabled & ~_idle(engine, m, enabled, invisible)
        for t in _bits_of(chosen & invisible):
            if engine.closure(m, enabled, t, 2) is None:  # not alone in its stubborn set
                continue
            known = index.get(engine.fire(m, t))
            if known is None or depth[known] > depth[head]:
                chosen = 1 << t
                break
        for t in _bits_of(chosen):
            reason = built.edge(head, t, engine.fire(m, t))
            if reason is not None:
                break
        head += 1
    return built.graph(reason, head, deadlocks, started, REDUCED)


def reduced_graph(net: Net, invisible: Collection[int], *, max_states: int | None = None,
                  timeout: float | None = None, max_memory: int | None = None,
                  ) -> ReachabilityGraph:
    """The reachability graph of ``net``, reduced so that it stays branching bisimilar
    to the full one when the transitions of ``invisible`` are internal.

    Parameters
    ----------
    net : Net
        Any place/transition net; bitset markings when it is ordinary and 1-safe.
    invisible : collection of int
        Indices of the internal transitions, which alone may be fired alone or dropped as
        idle loops; transitions that a state property reads must not be among them.
    max_states, timeout, max_memory : optional
        Budgets as for :func:`~petriflow.check.reachability_graph`; a net whose state
        space is infinite exhausts one (give one).

    Returns
    -------
    ReachabilityGraph
        A sub-graph of the full reachability graph, breadth-first numbered;
        ``space.method`` is ``"explicit+por(branching)"``.

    Examples
    --------
    Two independent internal loops and a visible step: the loops are idle, only the
    visible step is explored.

    >>> from petriflow.check import reachability_graph
    >>> from petriflow.nets import Net
    >>> net = Net.from_arcs(pre={"a": ["p"], "a2": ["p2"], "b": ["q"], "b2": ["q2"],
    ...                          "go": ["r"]},
    ...                     post={"a": ["p2"], "a2": ["p"], "b": ["q2"], "b2": ["q"],
    ...                           "go": ["s"]}, initial={"p": 1, "q": 1, "r": 1})
    >>> len(reduced_graph(net, [0, 1, 2, 3])), len(reachability_graph(net))
    (2, 8)
    """
    _check_budget("max_states", max_states, True)
    _check_budget("timeout", timeout, False)
    _check_budget("max_memory", max_memory, True)
    n = len(net.transitions)
    wrong = [t for t in invisible if not (isinstance(t, int | np.integer) and 0 <= t < n)]
    if wrong:
        raise CheckError(f"invisible names transition {wrong[0]!r}, but net {net.name!r} has "
                         f"transitions 0..{n - 1}")
    mask = sum(1 << int(t) for t in set(invisible))
    started = time.monotonic()
    if net.is_ordinary and all(k <= 1 for k in net.initial):
        try:
            return _search(_Bits(net), mask, max_states, timeout, max_memory, started)
        except _Unsafe:
            pass
    return _search(_Counts(net), mask, max_states, timeout, max_memory, started)
