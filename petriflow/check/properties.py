"""Properties of the reachable markings of a net, decided by breadth-first exploration.

Each check answers a :class:`~petriflow.check.Result`: ``holds`` after a complete
exploration (or, for dead transitions, once every transition has fired), ``violated`` with a
shortest witness :class:`~petriflow.check.Trace` (states are discovered in BFS order, so the
first witness found is at the smallest depth), or ``inconclusive`` with the budget that ran
out and the numbers reached.  A net whose exploration proves it unbounded is inconclusive for
every property but boundedness, which it violates.

The properties are those SEMANTICS.md section 8 asks of compiled nets: deadlock freedom
(with terminal markings allowed, e.g. an FSM in a final state), 1-safety and k-boundedness,
dead transitions, liveness (every transition can always fire again), home markings and
reversibility, and invariants over places such as
"exactly one active node" (:func:`exactly_one`, :func:`at_most_one`, :func:`never_both`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from petriflow.check._budget import Budget
from petriflow.check._explore import Search, graph_of, lookup, search
from petriflow.check._markings import sorted_unique
from petriflow.check._result import Result, Run, Stats, Trace, Verdict
from petriflow.errors import CheckError
from petriflow.nets import Marking, Net, fire, fire_sequence

__all__ = [
    "PlaceInvariant",
    "at_most_one",
    "check_bounded",
    "check_deadlock",
    "check_home_marking",
    "check_invariant",
    "check_live",
    "check_reversible",
    "check_safe",
    "exactly_one",
    "find_dead_transitions",
    "never_both",
]

IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]
#: Markings allowed to be dead: a predicate, or place names any of which marked suffices.
TerminalSpec = Callable[[Marking], bool] | Iterable[str] | str | None


# -- invariants over places ------------------------------------------------------------


@dataclass(frozen=True, slots=True, repr=False)
class PlaceInvariant:
    """A condition on the token counts of named places, evaluated on many markings at once.

    Build one with :func:`exactly_one`, :func:`at_most_one` or :func:`never_both`.
    """

    kind: str
    places: tuple[str, ...]

    def __repr__(self) -> str:
        if self.kind == "never_both":
            return f"never_both({self.places[0]!r}, {self.places[1]!r})"
        return f"{self.kind}({list(self.places)!r})"

    def evaluate(self, net: Net, counts: IntArray) -> BoolArray:
        """Whether each row of ``counts`` (markings of ``net``) satisfies the condition."""
        cols = [net.place_id(p) for p in self.places]
        chosen = counts[:, cols]
        if self.kind == "exactly_one":
            ok: BoolArray = chosen.sum(axis=1) == 1
        elif self.kind == "at_most_one":
            ok = chosen.sum(axis=1) <= 1
        elif self.kind == "never_both":
            ok = np.logical_not((chosen > 0).all(axis=1))
        else:
            raise AssertionError(f"unknown place invariant kind {self.kind!r}")
        return ok

    def holds_in(self, net: Net, marking: Sequence[int]) -> bool:
        """Whether one marking of ``net`` satisfies the condition.

        >>> net = Net.from_arcs(pre={"t": ["a"]}, post={"t": ["b"]}, initial={"a": 1})
        >>> exactly_one(["a", "b"]).holds_in(net, net.initial)
        True
        """
        row = np.asarray([list(marking)], dtype=np.int64)
        return bool(self.evaluate(net, row)[0])


def _names(places: Iterable[str] | str, what: str, at_least: int) -> tuple[str, ...]:
    names = (places,) if isinstance(places, str) else tuple(places)
    if len(names) < at_least or not all(isinstance(p, str) for p in names):
        raise CheckError(f"{what} needs at least {at_least} place name(s), not {places!r}")
    return names


def exactly_one(places: Iterable[str]) -> PlaceInvariant:
    """Exactly one token in total on ``places`` (e.g. "exactly one active node").

    >>> exactly_one(["idle", "busy"])
    exactly_one(['idle', 'busy'])
    """
    return PlaceInvariant("exactly_one", _names(places, "exactly_one", 1))


def at_most_one(places: Iterable[str]) -> PlaceInvariant:
    """At most one token in total on ``places`` (mutual exclusion).

    >>> at_most_one(["cs1", "cs2"])
    at_most_one(['cs1', 'cs2'])
    """
    return PlaceInvariant("at_most_one", _names(places, "at_most_one", 1))


def never_both(a: str, b: str) -> PlaceInvariant:
    """Places ``a`` and ``b`` are never marked at the same time.

    >>> never_both("open", "closed")
    never_both('open', 'closed')
    """
    return PlaceInvariant("never_both", _names((a, b), "never_both", 2))


# -- shared plumbing -------------------------------------------------------------------


def _fullest_place(net: Net, marking: Sequence[int]) -> str:
    """The place ``marking`` puts most tokens on: the one a bound check's witness names."""
    return net.places[int(np.argmax(marking))].name


def _stats(s: Search) -> Stats:
    return Stats(states=s.states, edges=s.edges, seconds=s.seconds, peak_bytes=s.peak_bytes,
                 method="explicit", stopped=not s.complete)


def _trace(s: Search, level: int, index: int, extra: Sequence[int] = ()) -> Trace:
    steps = (*s.trace(level, index), *extra)
    final = s.marking(level, index)
    for t in extra:
        final = fire(s.net, final, t)
    return Trace(s.net, tuple(steps), final)


def _inconclusive(name: str, s: Search, **details: object) -> Result:
    reason = s.reason or "the exploration stopped before it was complete"
    return Result(name, Verdict.INCONCLUSIVE, _stats(s), reason=reason, details=dict(details))


def _terminal_mask(net: Net, terminal: TerminalSpec) -> Callable[[IntArray], BoolArray]:
    if terminal is None:
        return lambda counts: np.zeros(len(counts), dtype=np.bool_)
    if callable(terminal):
        predicate = terminal

        def by_call(counts: IntArray) -> BoolArray:
            return np.fromiter((bool(predicate(Marking(int(n) for n in row)))
                                for row in counts), dtype=np.bool_, count=len(counts))

        return by_call
    names = (terminal,) if isinstance(terminal, str) else tuple(terminal)
    if not all(isinstance(p, str) for p in names):
        raise CheckError(f"terminal must be a predicate over markings or place names, "
                         f"not {terminal!r}")
    cols = [net.place_id(p) for p in names]

    def by_place(counts: IntArray) -> BoolArray:
        return np.asarray((counts[:, cols] > 0).any(axis=1), dtype=np.bool_)

    return by_place


def _less_time(budget: Budget, spent: float) -> Budget:
    """The budget left for a second search after a first one took ``spent`` seconds."""
    if budget.timeout is None:
        return budget
    # A spent budget still lets the second search start; it stops after its first chunk.
    left = max(budget.timeout - spent, 1e-6)
    return Budget(budget.max_states, left, budget.max_memory, budget.max_depth)


#: Places plus transitions above which the checks reduce a net by default.
REDUCE_ABOVE = 200


def _reduces(net: Net, reduce: bool | None) -> bool:
    if reduce is None:
        return len(net.places) + len(net.transitions) > REDUCE_ABOVE
    return bool(reduce)


# -- the properties --------------------------------------------------------------------


def check_deadlock(
    net: Net,
    *,
    terminal: TerminalSpec = None,
    por: bool = True,
    dfs: bool = True,
    structural: bool = False,
    reduce: bool | None = None,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    progress: bool | None = None,
    on_found: Callable[[Result], None] | None = None,
    symbolic: bool = True,
) -> Result:
    """Whether no reachable marking is dead (enables nothing) without being terminal.

    The methods allowed run as one portfolio under the one budget (see
    :mod:`petriflow.check._portfolio`): structural proofs, a depth-first search, and a
    breadth-first search, reduced by stubborn sets where a short probe sees them reduce.
    ``Result.runs`` says which ran and for how long; a deadlock found first by a search
    whose traces need not be shortest is searched again breadth-first for a shortest
    trace in the time left (``Result.shortest`` says whether that succeeded).

    Parameters
    ----------
    net : Net
        Any place/transition net.
    terminal : callable or place names, optional
        Dead markings that are allowed: ``terminal(marking) -> bool``, or place names (one
        name or several) any of which marked makes a dead marking terminal.  By default
        the places whose role is ``"final"`` (the final states of a compiled FSM,
        SEMANTICS.md section 9) are terminal; pass ``()`` to allow no dead marking at all.
    por : bool
        Let stubborn sets reduce the searches (``find_deadlock_por``, and the depth-first
        search's successors).
    dfs : bool
        Run a depth-first search for a deadlock beside the breadth-first one.
    structural : bool
        Try the structural proofs (siphons and traps, the state equation) too.  They rule
        out every dead marking, terminal ones included.
    reduce : bool, optional
        Check the net reduced by the deadlock-preserving rules of
        :mod:`petriflow.check.reductions` instead (when they remove anything); a deadlock
        found there is lifted to a firing sequence of ``net``, checked by firing it, and
        shortened on ``net`` in the time left.  ``details["reduction"]`` says what was
        removed; the state counts are then those of the reduced net.  By default
        (``None``) nets of more than ``REDUCE_ABOVE`` places and transitions are
        reduced: on smaller ones the searches and proofs answer at once anyway, with
        shortest traces; ``True`` reduces any net, ``False`` none.
    max_states, timeout, max_memory, progress
        Budgets and progress, as for :func:`~petriflow.check.explore`; ``timeout`` and
        ``max_memory`` bound the whole check, ``max_states`` each search.
    on_found : callable, optional
        Called with the first violation found when shortening it takes a while (the
        answer, reported at once).  Either way a violation's ``details["found_after"]``
        says how many seconds into the check the first one was found.
    symbolic : bool
        Let the symbolic search (:mod:`petriflow.check.symbolic`: every marking at once
        as a BDD, for 1-safe nets) take part, where CUDD (the ``dd`` package) is
        installed.  It decides where markings multiply (parts that run side by side); a
        deadlock it finds is shortened like the depth-first search's.

    Returns
    -------
    Result
        Property ``"deadlock"``; ``violated`` with a trace to a deadlock.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"a": ["p"]}, post={"a": ["done"]}, initial={"p": 1})
    >>> r = check_deadlock(net)
    >>> r.verdict, r.trace.names, r.shortest
    (Verdict.VIOLATED, ('a',), True)
    >>> check_deadlock(net, terminal=["done"]).verdict
    Verdict.HOLDS
    """
    from petriflow.check._portfolio import Methods, check_deadlock_portfolio, in_whole_budget

    budget = Budget.of(max_states, timeout, max_memory)
    if terminal is None:
        terminal = [p.name for p in net.places if p.role == "final"] or None
    elif not callable(terminal) and not isinstance(terminal, str):
        terminal = tuple(terminal) or None
    mask = _terminal_mask(net, terminal)
    is_terminal: Callable[[Marking], bool] | None = None
    if terminal is not None:

        def is_terminal(marking: Marking) -> bool:
            row = np.asarray([list(marking)], dtype=np.int64)
            return bool(mask(row)[0])

    started = time.monotonic()
    found_at: list[float] = []

    def seen() -> None:
        if not found_at:
            found_at.append(time.monotonic())

    methods = Methods(por, dfs, structural, symbolic, progress, on_found, seen)
    probed = None
    if _reduces(net, reduce):
        from petriflow.check._portfolio import depth_first_probe, reduced_deadlock

        # By default a space the depth-first search sees at once needs no reduction; where
        # the reduction removes nothing, the unreduced check goes on with the probe.
        probed = None if reduce else depth_first_probe(net, is_terminal, budget, methods)
        if probed is None or not probed.decided:
            named = (() if terminal is None or callable(terminal) else
                     (terminal,) if isinstance(terminal, str) else tuple(terminal))
            answer = reduced_deadlock(net, mask=mask, terminal=is_terminal,
                                      budget=_rest(budget, started), methods=methods,
                                      keep=named, delay=not callable(terminal))
            if answer is not None:
                if probed is not None:  # the probe on the original net ran first
                    answer = replace(answer, runs=(Run(probed.method, probed.seconds,
                                                       "stopped", probed.states),
                                                   *answer.runs))
                return _found_after(in_whole_budget(answer, budget), started, found_at)
    return _found_after(in_whole_budget(check_deadlock_portfolio(
        net, mask=mask, terminal=is_terminal, budget=_rest(budget, started),
        methods=methods, probed=probed), budget), started, found_at)


def _found_after(result: Result, started: float, found_at: list[float]) -> Result:
    """``result``, a violation's ``details["found_after"]`` set: the seconds from
    ``started`` until the first violation was found (``found_at``, before its trace was
    shortened), or until now."""
    if not result.violated:
        return result
    at = found_at[0] if found_at else time.monotonic()
    return replace(result, details=dict(result.details, found_after=at - started))


def _rest(budget: Budget, started: float) -> Budget:
    """``budget`` less the time spent since ``started`` (``time.monotonic``)."""
    if budget.timeout is None:
        return budget
    return replace(budget, timeout=max(1e-3, budget.timeout - (time.monotonic() - started)))


def check_bounded(
    net: Net,
    k: int,
    *,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    progress: bool | None = None,
) -> Result:
    """Whether no reachable marking puts more than ``k`` tokens on one place.

    An unbounded net is detected as such (a marking strictly covering one of its
    ancestors; ``details["unbounded"]`` is then true); the search then goes on only as deep
    as the pumped witness, so the trace is still a shortest one unless a budget runs out
    first (``details["shortest"]`` is then false).

    Returns
    -------
    Result
        Property ``"bounded"`` with ``details["k"]``; ``violated`` with a shortest trace to
        a marking with more than ``k`` tokens on a place (``details["place"]`` names it).

    Examples
    --------
    >>> grow = Net.from_arcs(pre={"t": ["p"]}, post={"t": {"p": 2}}, initial={"p": 1})
    >>> r = check_bounded(grow, 3)
    >>> r.verdict, r.trace.names, r.details["unbounded"]
    (Verdict.VIOLATED, ('t', 't', 't'), True)
    """
    if not isinstance(k, int) or isinstance(k, bool) or k < 0:
        raise CheckError(f"k={k!r} is not a bound; give an int >= 0")
    return _bounded(net, k, "bounded", Budget.of(max_states, timeout, max_memory), progress)


def check_safe(
    net: Net,
    *,
    dfs: bool = True,
    structural: bool = False,
    reduce: bool | None = None,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    progress: bool | None = None,
    symbolic: bool = True,
) -> Result:
    """Whether the net is 1-safe: no reachable marking puts two tokens on one place.

    The methods allowed share the one budget, as for :func:`check_deadlock`: the place
    invariant proof (``structural``), a depth-first search for an unsafe step (``dfs``),
    the symbolic search (``symbolic``, where CUDD is installed) and the breadth-first
    search, which also shortens what the others find.
    With ``reduce`` (by default on nets of more than ``REDUCE_ABOVE`` places and
    transitions, as for :func:`check_deadlock`) they run on the net reduced by the rules
    of :mod:`petriflow.check.reductions` that keep 1-safety of every place (a place is
    only removed once it is proved to hold at most one token); a violation found there is
    lifted to ``net`` and shortened on it in the time left.

    Returns
    -------
    Result
        Property ``"safe"``; ``violated`` with a trace to an unsafe marking.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q", "r"]}, initial={"p": 1, "q": 1})
    >>> r = check_safe(net)
    >>> r.verdict, r.trace.names, r.details["place"]
    (Verdict.VIOLATED, ('t',), 'q')
    """
    from petriflow.check._portfolio import in_whole_budget

    budget = Budget.of(max_states, timeout, max_memory)
    if _reduces(net, reduce):
        from petriflow.check._portfolio import reduced_safe

        answer = reduced_safe(net, budget=budget, dfs=dfs, structural=structural,
                              progress=progress, symbolic=symbolic)
        if answer is not None:
            return in_whole_budget(answer, budget)
    return in_whole_budget(_safe(net, budget, dfs, structural, progress, symbolic), budget)


def _safe(net: Net, budget: Budget, dfs: bool, structural: bool,
          progress: bool | None, symbolic: bool = True) -> Result:
    from petriflow.check._portfolio import check_safe_portfolio

    if not dfs and not structural and not symbolic:
        return _bounded(net, 1, "safe", budget, progress)

    def full_check(b: Budget, tick: Callable[[int], None] | None) -> Result:
        return _bounded(net, 1, "safe", b, progress, tick)

    return check_safe_portfolio(net, full_check=full_check, budget=budget, dfs=dfs,
                                structural=structural, symbolic=symbolic)


def _bounded(net: Net, k: int, name: str, budget: Budget, progress: bool | None,
             tick: Callable[[int], None] | None = None) -> Result:
    def over(level: int, counts: IntArray) -> int | None:
        bad = np.flatnonzero(counts.max(axis=1, initial=0) > k)
        return int(bad[0]) if len(bad) else None

    def violated(s: Search, trace: Trace, **details: object) -> Result:
        place = _fullest_place(net, trace.final)
        return Result(name, Verdict.VIOLATED, _stats(s), trace=trace,
                      details={"k": k, "place": place, **details})

    s = search(net, budget, progress=progress, check=over, cover=True, stop_unsafe=k >= 1,
               counts=k == 0, tick=tick)
    if s.hit is not None and s.hit.kind == "unsafe" and s.hit.transition is not None:
        if k == 1:
            return violated(s, _trace(s, s.hit.level, s.hit.index, (s.hit.transition,)))
        s = search(net, budget, progress=progress, check=over, cover=True, counts=True,
                   tick=tick)
    if s.hit is not None and s.hit.kind == "state":
        return violated(s, _trace(s, s.hit.level, s.hit.index))
    if s.hit is not None and s.hit.kind == "cover" and s.hit.ancestor is not None:
        pumped = _pumped(s, k)
        left = _less_time(budget, s.seconds)
        deeper = Budget(left.max_states, left.timeout, left.max_memory, len(pumped))
        again = search(net, deeper, progress=progress, check=over, counts=True, tick=tick)
        if again.hit is not None and again.hit.kind == "state":
            return violated(again, _trace(again, again.hit.level, again.hit.index),
                            unbounded=True)
        return Result(name, Verdict.VIOLATED, _stats(again), trace=pumped,
                      reason=again.reason, details={"k": k, "unbounded": True,
                                                    "shortest": False,
                                                    "place": _fullest_place(
                                                        net, pumped.final)})
    if s.complete:
        return Result(name, Verdict.HOLDS, _stats(s), details={"k": k})
    return _inconclusive(name, s, k=k)


def _pumped(s: Search, k: int) -> Trace:
    """Repeat the covering cycle of an unbounded net until a place holds more than ``k``."""
    if s.hit is None or s.hit.ancestor is None:
        raise AssertionError("no covering pair to pump")
    depth, a_index = s.hit.ancestor
    big = s.marking(s.hit.level, s.hit.index)
    small = s.marking(depth, a_index)
    steps = s.trace(s.hit.level, s.hit.index)
    cycle = steps[depth:]
    growth = [b - a for a, b in zip(small, big, strict=True)]
    rounds = min(max(0, -(-(k + 1 - b) // g)) for b, g in zip(big, growth, strict=True) if g > 0)
    steps = steps + cycle * rounds
    return Trace(s.net, tuple(steps), fire_sequence(s.net, steps))


def find_dead_transitions(
    net: Net,
    *,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    progress: bool | None = None,
    reduce: bool | None = None,
    symbolic: bool = True,
) -> Result:
    """Which transitions no reachable marking enables.

    The search stops as soon as every transition has been seen enabled.  With ``reduce``
    (by default on nets of more than ``REDUCE_ABOVE`` places and transitions) it runs on
    the net reduced by the rules that keep whether each transition can fire
    (:func:`~petriflow.check._portfolio.reduced_dead_transitions`), and
    ``details["reduction"]`` says what they removed.  With ``symbolic`` (and CUDD
    installed) a 1-safe net is first searched symbolically
    (:mod:`petriflow.check.symbolic`) for half the time: it holds every reachable marking
    where the explicit search stores each, and a transition none of them enables never
    fires.

    Returns
    -------
    Result
        Property ``"no-dead-transitions"``; ``violated`` lists the dead transitions' names
        in ``details["dead"]`` (there is no trace: nothing witnesses that a transition never
        fires but the whole state space).  When inconclusive, ``details["not_seen"]`` lists
        the transitions not yet seen enabled.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, initial={"p": 1})
    >>> r = find_dead_transitions(net)
    >>> r.verdict, r.details["dead"]
    (Verdict.VIOLATED, ['b'])
    """
    budget = Budget.of(max_states, timeout, max_memory)
    if _reduces(net, reduce):
        from petriflow.check._portfolio import reduced_dead_transitions

        def find(reduced: Net, left: float | None) -> Result:
            return _dead_transitions(reduced, replace(budget, timeout=left), progress,
                                     symbolic)

        answer = reduced_dead_transitions(net, find, budget.timeout)
        if answer is not None:
            return answer
    return _dead_transitions(net, budget, progress, symbolic)


def dead_symbolically(net: Net, timeout: float | None,
                      max_states: int | None) -> tuple[Result | None, float | None]:
    """The dead transitions of a 1-safe ``net`` from a symbolic search given half of
    ``timeout`` (``None``: to its end), or ``None`` when it does not end with every
    marking (the net is not 1-safe, CUDD is missing, a budget ran out); and the time
    left of ``timeout``.  An explicit search goes first for ``_DEAD_PROBE`` seconds (at
    most a tenth of ``timeout``): it stops as soon as every transition has fired, which
    on a net without dead transitions is often long before the symbolic search has
    every marking."""
    from petriflow.check.symbolic import available, symbolic_explore

    if not net.initial.is_safe() or not available():
        return None, timeout
    started = time.monotonic()
    probe = _DEAD_PROBE if timeout is None else min(_DEAD_PROBE, timeout / 10)
    found = _explicit_dead(net, Budget.of(max_states, probe, None), False)
    if not found.inconclusive:
        return found, None
    left = None if timeout is None else max(timeout - (time.monotonic() - started), 1e-3)
    space = symbolic_explore(net, timeout=None if left is None else left / 2,
                             max_states=max_states, deadlocks=False, fireable=True)
    left = None if timeout is None else max(timeout - (time.monotonic() - started), 1e-3)
    if not space.complete or space.fireable is None:
        return None, left
    dead = [t.name for i, t in enumerate(net.transitions) if i not in space.fireable]
    verdict = Verdict.VIOLATED if dead else Verdict.HOLDS
    stats = Stats(space.states, 0, space.seconds, 0, "symbolic")
    runs = (Run("explicit", found.stats.seconds, "stopped", found.stats.states),
            Run("symbolic", space.seconds, verdict.value, space.states))
    return Result("no-dead-transitions", verdict, stats, details={"dead": dead},
                  runs=runs), left


def _dead_transitions(net: Net, budget: Budget, progress: bool | None,
                      symbolic: bool) -> Result:
    if symbolic:
        answer, left = dead_symbolically(net, budget.timeout, budget.max_states)
        if answer is not None:
            return answer
        budget = replace(budget, timeout=left)
    return _explicit_dead(net, budget, progress)


def _explicit_dead(net: Net, budget: Budget, progress: bool | None) -> Result:
    s = search(net, budget, progress=progress, until_all_fired=True, cover=True)
    unseen = [net.transitions[t].name for t in np.flatnonzero(~s.fired)]
    if not unseen:
        return Result("no-dead-transitions", Verdict.HOLDS, _stats(s), details={"dead": []})
    if s.complete:
        return Result("no-dead-transitions", Verdict.VIOLATED, _stats(s),
                      details={"dead": unseen})
    return _inconclusive("no-dead-transitions", s, not_seen=unseen)


def check_live(
    net: Net,
    *,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    progress: bool | None = None,
    symbolic: bool = True,
) -> Result:
    """Whether every transition is live: from every reachable marking it can fire again.

    This is liveness as Petri net theory uses the word (L4 liveness; Murata 1989, section
    IV-C), much stronger than the absence of dead transitions
    (:func:`find_dead_transitions`, which a net that deadlocks after firing everything once
    passes).  A transition is live exactly when every terminal strongly connected component
    of the reachability graph (one no firing leaves) fires it: from anywhere the run can
    enter such a component and never leave it.  A dead marking is such a component firing
    nothing, so a net that can deadlock, or end in a final marking, is not live.  The whole
    reachability graph is built, with its edges.

    On a net of more than ``REDUCE_ABOVE`` places and transitions, where the whole graph
    is seldom in reach, the dead transitions are looked for first, with half of
    ``timeout`` (:func:`find_dead_transitions`: on the reduced net, symbolically where it
    is 1-safe): a transition that never fires is not live.  Where none is dead and the
    net is reversible (:func:`check_reversible`, in the same half), every transition is
    live: from any marking the initial one is reached again, and from it each fires.

    Returns
    -------
    Result
        Property ``"live"``; ``violated`` with a shortest trace into a terminal component
        that misses some transitions, named in ``details["not_live"]`` (from the trace's
        final marking they can never fire again); or, when a transition is dead, the
        empty trace, with the dead transitions as ``details["not_live"]`` and
        ``details["dead"]`` true.  ``inconclusive`` when a budget runs out: liveness
        needs the complete graph.

    Examples
    --------
    >>> loop = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
    ...                      initial={"a": 1})
    >>> check_live(loop).verdict
    Verdict.HOLDS
    >>> once = Net.from_arcs(pre={"start": ["s"], "go": ["a"], "back": ["b"]},
    ...                      post={"start": ["a"], "go": ["b"], "back": ["a"]}, initial={"s": 1})
    >>> r = check_live(once)
    >>> r.verdict, r.trace.names, r.details["not_live"]
    (Verdict.VIOLATED, ('start',), ['start'])
    """
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    budget = Budget.of(max_states, timeout, max_memory)
    if _reduces(net, None):
        started = time.monotonic()
        dead = find_dead_transitions(net, max_states=max_states, max_memory=max_memory,
                                     timeout=None if timeout is None else timeout / 2,
                                     progress=False, symbolic=symbolic)
        if dead.violated:
            return Result("live", Verdict.VIOLATED, dead.stats,
                          trace=Trace(net, (), net.initial), runs=dead.runs,
                          details={"not_live": dead.details["dead"], "dead": True},
                          reason="these transitions never fire, from the initial marking on")
        if dead.holds:
            half = None if timeout is None else max(timeout / 2 - (time.monotonic()
                                                                   - started), 1e-3)
            back = check_reversible(net, max_states=max_states, max_memory=max_memory,
                                    timeout=half, progress=False, symbolic=symbolic)
            if back.holds:  # from anywhere back to the start, whence each fires
                return Result("live", Verdict.HOLDS, back.stats,
                              runs=(*dead.runs, *back.runs),
                              reason="every transition fires from the initial marking, "
                                     "and the initial marking can always be reached again")
        if timeout is not None:
            budget = replace(budget, timeout=max(timeout - (time.monotonic() - started),
                                                 1e-3))
    s = search(net, budget, progress=progress, cover=True)
    if not s.complete:
        return _inconclusive("live", s)
    graph = graph_of(s)
    if not graph.complete:  # the edges would not fit in max_memory
        return Result("live", Verdict.INCONCLUSIVE, _stats(s),
                      reason=f"liveness needs the edges of the reachability graph: "
                             f"{graph.space.reason}")
    n, n_trans = len(graph), len(net.transitions)
    edges = csr_matrix((np.ones(len(graph.sources), dtype=np.int8),
                        (graph.sources, graph.targets)), shape=(n, n))
    _, component = connected_components(edges, directed=True, connection="strong")
    src, dst = component[graph.sources], component[graph.targets]
    left = np.zeros(int(component.max()) + 1, dtype=np.bool_)
    left[src[src != dst]] = True
    fired = np.zeros((len(left), n_trans), dtype=np.bool_)
    fired[src, graph.transitions] = True
    lacking = ~left & ~fired.all(axis=1)
    if not lacking.any():
        return Result("live", Verdict.HOLDS, _stats(s))
    # the shallowest state of a lacking component: a shortest run after which some
    # transition can never fire again
    candidates = np.flatnonzero(lacking[component])
    state = int(candidates[np.argmin(graph.depth[candidates])])
    missing = [net.transitions[t].name for t in np.flatnonzero(~fired[component[state]])]
    level, index = s.level_of(state)
    return Result("live", Verdict.VIOLATED, _stats(s), trace=_trace(s, level, index),
                  details={"not_live": missing,
                           "terminal_components": int((~left).sum())})


def check_invariant(
    net: Net,
    predicate: PlaceInvariant | Callable[[Marking], bool],
    *,
    name: str | None = None,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    progress: bool | None = None,
    reduce: bool | None = None,
) -> Result:
    """Whether every reachable marking satisfies ``predicate``.

    Parameters
    ----------
    predicate : PlaceInvariant or callable
        :func:`exactly_one`, :func:`at_most_one`, :func:`never_both` (evaluated on whole
        BFS levels at once), or any ``predicate(marking) -> bool`` (called per marking).
    name : str, optional
        The property's name in the result (default: the invariant's repr, or
        ``"invariant"``).
    reduce : bool, optional
        Search the net reduced by the rules that keep coverability of the invariant's
        places (:data:`~petriflow.check.reductions.COVER`), by default on nets of more
        than ``REDUCE_ABOVE`` places and transitions.  Only for :func:`at_most_one` and
        :func:`never_both`, whose violations are closed upwards (a marking with more
        tokens on those places violates them too); :func:`exactly_one` and callables are
        searched on the net as it is, whatever ``reduce`` says.  A violation found on the
        reduced net is lifted to ``net`` and shortened there in the time left; the
        result's ``details["reduction"]`` says what was removed.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
    ...                     initial={"a": 1})
    >>> check_invariant(net, exactly_one(["a", "b"])).verdict
    Verdict.HOLDS
    >>> r = check_invariant(net, lambda m: m[1] == 0, name="b stays empty")
    >>> r.property, r.verdict, r.trace.names
    ('b stays empty', Verdict.VIOLATED, ('go',))
    """
    if isinstance(predicate, PlaceInvariant):
        for p in predicate.places:
            net.place_id(p)
        invariant = predicate

        def on(expand: Callable[[IntArray], IntArray]) -> Callable[[int, IntArray], int | None]:
            # the invariant on the markings of a net whose rows ``expand`` makes ``net``'s
            def vector(level: int, counts: IntArray) -> int | None:
                bad = np.flatnonzero(~invariant.evaluate(net, expand(counts)))
                return int(bad[0]) if len(bad) else None
            return vector

        check = on(lambda counts: counts)
        label = name or repr(predicate)
    elif callable(predicate):
        call = predicate

        def each(level: int, counts: IntArray) -> int | None:
            for i, row in enumerate(counts):
                if not call(Marking(int(n) for n in row)):
                    return i
            return None

        check = each
        label = name or "invariant"
    else:
        raise CheckError(f"predicate must be a PlaceInvariant or a callable on markings, "
                         f"not {predicate!r}")
    budget = Budget.of(max_states, timeout, max_memory)
    if (isinstance(predicate, PlaceInvariant) and predicate.kind in _UPWARD
            and _reduces(net, reduce)):
        from petriflow.check._portfolio import reduced_invariant

        answer = reduced_invariant(net, predicate.places, label, budget, progress,
                                   lambda red: on(red.expand_rows), check)
        if answer is not None:
            return answer
    return _invariant(net, check, label, budget, progress)


#: Seconds of the explicit search before the symbolic one, for dead transitions.
_DEAD_PROBE = 0.5
#: The place invariants whose violations are closed upwards: more tokens on their places
#: violate them too, so the reductions that keep coverability keep their answer.
_UPWARD = ("at_most_one", "never_both")


def _invariant(net: Net, check: Callable[[int, IntArray], int | None], label: str,
               budget: Budget, progress: bool | None) -> Result:
    """A breadth-first search of ``net`` for a marking ``check`` picks out."""
    s = search(net, budget, progress=progress, check=check, cover=True)
    if s.hit is not None and s.hit.kind == "state":
        return Result(label, Verdict.VIOLATED, _stats(s),
                      trace=_trace(s, s.hit.level, s.hit.index))
    if s.complete:
        return Result(label, Verdict.HOLDS, _stats(s))
    return _inconclusive(label, s)


def check_home_marking(
    net: Net,
    marking: Sequence[int],
    *,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    progress: bool | None = None,
) -> Result:
    """Whether ``marking`` is a home marking: every reachable marking can reach it.

    The whole state space is explored, then searched backwards from ``marking``.

    Returns
    -------
    Result
        Property ``"home-marking"``; ``violated`` with a shortest trace to a reachable
        marking from which ``marking`` cannot be reached (the empty trace when ``marking``
        is not reachable at all; ``details["reachable"]`` says which).

    Examples
    --------
    >>> net = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["q"], "b": ["r"]},
    ...                     initial={"p": 1})
    >>> r = check_home_marking(net, net.marking({"q": 1}))
    >>> r.verdict, r.trace.names
    (Verdict.VIOLATED, ('a', 'b'))
    >>> check_home_marking(net, net.marking({"r": 1})).verdict
    Verdict.HOLDS
    """
    return _home(net, marking, "home-marking", Budget.of(max_states, timeout, max_memory),
                 progress)


def check_reversible(
    net: Net,
    *,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    progress: bool | None = None,
    symbolic: bool = True,
) -> Result:
    """Whether the net is reversible: its initial marking is a home marking.

    On a 1-safe net of more than ``REDUCE_ABOVE`` places and transitions the symbolic
    search goes first for half of ``timeout``, on the net reduced by the rules that keep
    reversibility (:func:`~petriflow.check._portfolio.reduced_reversible`): it holds every
    reachable marking, then goes backwards from the initial one.  A trace it gives leads
    to a marking from which the initial one cannot be reached; it need not be shortest.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
    ...                     initial={"a": 1})
    >>> check_reversible(net).verdict
    Verdict.HOLDS
    """
    budget = Budget.of(max_states, timeout, max_memory)
    if symbolic and _reduces(net, None):
        from petriflow.check._portfolio import reduced_reversible

        started = time.monotonic()
        answer = reduced_reversible(net, budget, None if timeout is None else timeout / 2)
        if answer is not None:
            return answer
        if timeout is not None:
            budget = replace(budget, timeout=max(timeout - (time.monotonic() - started), 1e-3))
    return _home(net, net.initial, "reversible", budget, progress)


def _home(net: Net, marking: Sequence[int], name: str, budget: Budget,
          progress: bool | None) -> Result:
    target = Marking(marking)
    s = search(net, budget, progress=progress, cover=True)
    if not s.complete:
        return _inconclusive(name, s)
    key = s.key_of(target)
    sorted_keys, numbers = s.global_index()
    home = -1 if key is None else int(lookup(s, sorted_keys, numbers, key)[0])
    if home < 0:
        return Result(name, Verdict.VIOLATED, _stats(s), trace=Trace(net, (), net.initial),
                      details={"reachable": False})
    in_order = np.concatenate(s.levels)
    reaches = np.zeros(s.states, dtype=np.bool_)
    reaches[home] = True
    frontier = np.asarray([home], dtype=np.int64)
    step = max(1, (1 << 18) // max(1, len(net.transitions)))
    while len(frontier):
        found: list[IntArray] = []
        for lo in range(0, len(frontier), step):
            rows = s.rep.rows(in_order[frontier[lo: lo + step]])
            _, _, cand = s.rep.predecessors(rows)
            ids = lookup(s, sorted_keys, numbers, s.rep.keys(cand))
            ids = ids[ids >= 0]
            found.append(np.asarray(sorted_unique(ids[~reaches[ids]]), dtype=np.int64))
        frontier = np.asarray(sorted_unique(np.concatenate(found)), dtype=np.int64)
        reaches[frontier] = True
    stuck = np.flatnonzero(~reaches)
    if len(stuck) == 0:
        return Result(name, Verdict.HOLDS, _stats(s))
    level, index = s.level_of(int(stuck[0]))
    return Result(name, Verdict.VIOLATED, _stats(s), trace=_trace(s, level, index),
                  details={"reachable": True, "stuck": len(stuck)})
