"""A portfolio under one budget: structural proofs; reduced, full, depth-first, symbolic search.

No method is best on every net.  A structural proof answers instantly or never; a
breadth-first search (reduced by stubborn sets, or full) proves absence of a violation
fastest and gives shortest witnesses, but must store whole levels before it goes deeper;
a depth-first search reaches a deep violation after storing little more than its path.
Run one after the other with a budget each, the first can spend the budget of the one that
would answer.  So they share **one** deadline and memory budget (the depth-first search
may hold ``1 / _DFS_MEMORY`` of the memory, the breadth-first ones the rest):

1. A depth-first probe, along stubborn sets (full successor sets without ``por``), runs
   to ``_DFS_PROBE_STATES`` markings: it finds a shallow violation, or sees a small
   reduced space whole, in a millisecond.  Where the sets are thin (they keep at most
   ``_THIN_SETS`` of the enabled transitions) it goes on to ``_DFS_PROBE`` seconds: a
   deadlock hundreds of steps deep is then found in tens of milliseconds (see
   :func:`_dfs_probe`).  On a net to be reduced (:mod:`petriflow.check.reductions`) it
   runs before the reduction, which then need not be computed.  Then a full
   breadth-first search runs to ``_PROBE_STATES`` markings and ``_PROBE`` seconds: it
   settles small spaces, with shortest traces.
2. Where the probes did not decide, the structural proofs run: on a small net (up to
   ``_SMALL`` places and transitions) with a short slice of the budget (z3 answers them
   in milliseconds there), on a larger one, after the reduced probe of step 3, with the
   z3 budgets they had before they were put in a portfolio (``_LARGE_DEADLOCK_PROOF``,
   ``_LARGE_SAFE_PROOF``; at most half the time left): on a compiled robot graph the
   state space is astronomic and a proof is what answers.  They take turns with z3
   timeouts from ``_FIRST_ROUND`` seconds up, doubled each round, so that a query z3
   cannot finish does not hold back one it finishes at once.  Before the reduced probe,
   the large net's proofs and the symbolic search's first slice, the depth-first search
   catches up on its share of the time (as in step 3; a small net's proofs, which answer
   in milliseconds, come first).  (A 1-safety check has no full probe: its breadth-first
   search is the main one.)
3. The main search is breadth-first: reduced when stubborn sets thin the space enough to
   pay for their cost per marking, full otherwise (:func:`_probe_reduction`).  After each
   of its chunks the other methods get their share of the time spent so far.  The
   depth-first search gets ``_DFS_SHARE``, more (up to ``_DFS_MOST``) while it stores
   markings faster than the other searches do (both then explore alike, and the faster is
   the likelier to finish), and its first ``_DFS_GRACE`` seconds on top (a violation a
   few hundred steps deep is then found in well under a second).  The structural proofs
   get ``_STRUCTURAL_SHARE`` (retried with a doubled z3 timeout each time).
4. A violation found by a method whose witnesses need not be shortest is reported at once
   (``on_found``, after ``_NOTIFY_AFTER`` seconds of shortening; ``details["found_after"]``
   says when it was found) and then shortened by the full breadth-first search, bounded
   by the witness's length, in the time left (without a timeout: ``_SHORTEN`` seconds or
   ``_SHORTEN_FACTOR`` times as long as the check took until then, whichever is longer);
   the result says whether the trace is the shortest (:attr:`Result.shortest`).
5. Where the main search stops on a budget other than time (states, memory, an unbounded
   net) the symbolic and then the depth-first search go on with the time left.
6. The symbolic search (:mod:`petriflow.check.symbolic`, on nets whose initial marking
   is 1-safe, where CUDD is installed) gets ``_SYMBOLIC_FIRST`` seconds after the probes
   and ``_SYMBOLIC_SHARE`` of the time after that, ``_SYMBOLIC_MOST`` while it finds
   markings ``_SYMBOLIC_LEAD`` times as fast as the other searches, resumed where it
   paused.  It decides 1-safety either way, deadlock freedom once it has every marking
   (a net that proves not 1-safe leaves it to the others); its traces are shortened like
   the depth-first search's.

Answers stay exact: ``holds`` only from a proof or a complete (reduced) exploration,
``violated`` only with a trace that fires on the net, otherwise ``inconclusive``.
:attr:`Result.runs` says which methods ran, for how long, and with what outcome.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from petriflow.check._budget import Budget
from petriflow.check._dfs import DepthFirst
from petriflow.check._explore import Search, search
from petriflow.check._result import Result, Run, Stats, Trace, Verdict
from petriflow.check._stubborn_bfs import reduced_search
from petriflow.check.properties import _fullest_place, _stats
from petriflow.check.reductions import Reduction
from petriflow.check.symbolic import LEAST_MEMORY, SymbolicSearch
from petriflow.nets import Marking, Net, enabled, fire_sequence

__all__ = ["check_deadlock_portfolio", "check_safe_portfolio", "reduced_deadlock",
           "reduced_safe"]

IntArray = np.ndarray
#: Places plus transitions up to which the structural proofs get the short z3 timeouts
#: (see _Portfolio.structural_proof).
_SMALL = 200
#: Seconds of the full-search probe (and at most this share of a timeout, as for each
#: probe): a space of about 10,000 markings is settled in it, and it is under 1% of any
#: check whose main search runs for 2 s or more.
_PROBE = 0.02
_PROBE_SHARE = 0.02
#: The full-search probe runs to this many states whatever the clock says (a space this
#: small is settled in milliseconds, so the answer and the method that gave it do not
#: depend on how loaded the machine is), and to ``_PROBE`` seconds beyond (at most
#: ``_PROBE_LONGEST`` in all: a net whose states are that slow gets no more).
_PROBE_STATES = 4096
#: The depth-first probe along stubborn sets, first of all: its markings whatever the
#: clock says, and its seconds beyond where the sets are thin (it computes a stubborn set
#: per marking in pure Python, slower by the marking than the full search, so a space it
#: does not see at once goes to the full probe unless the sets promise a narrow one; see
#: _dfs_probe).  Without stubborn sets (a 1-safety check, ``por=False``) it gets
#: ``_PROBE_STATES`` markings and ``_PROBE`` seconds.
_DFS_PROBE_STATES = 32
_DFS_PROBE = 0.05
#: The share of the enabled transitions (summed over the markings the probe expanded)
#: under which stubborn sets count as thin (see _dfs_probe).
_THIN_SETS = 1 / 3
#: The markings the reduced search's probe stores (it is slower by the marking).
_REDUCED_PROBE_STATES = 1024
_PROBE_LONGEST = 0.5
#: Shares of the main search's elapsed time that the other methods get.
_DFS_SHARE = 0.08
_DFS_MOST = 0.5
_STRUCTURAL_SHARE = 0.05
#: The z3 timeouts of the structural proofs on a net of more than ``_SMALL`` places and
#: transitions, tried once the probes have not decided (as long as the proofs took before
#: they were put in a portfolio: PATSY's invariant proof of 1-safety needs about 6 s).
_LARGE_DEADLOCK_PROOF = 10.0
_LARGE_SAFE_PROOF = 30.0
#: The first z3 timeout of a structural proof run from the main search.
_FIRST_PROOF = 0.05
#: The z3 timeout of the first round of proofs before the main search (doubled each round
#: up to the limit above; see _Structural.escalate).
_FIRST_ROUND = 0.5
#: How many times deeper the reduced probe must get to be chosen.
_THINNER = 2
#: Without a timeout, a violation found is shortened for at most this many seconds, or
#: this many times as long as it took to find it, whichever is longer.
_SHORTEN = 5.0
_SHORTEN_FACTOR = 1.0
#: Seconds of the main search during which the depth-first search may take as much time
#: again as the main search (its share comes on top).
_DFS_GRACE = 0.25
#: The least slice worth giving a method beside the main search.
_LEAST_SLICE = 2e-3
#: Seconds of shortening after which a violation already found is reported.
_NOTIFY_AFTER = 1.0
#: Seconds the depth-first search at least goes on after the main search stopped short.
_GO_ON = 0.2
#: The share of the memory budget the depth-first search may hold.
_DFS_MEMORY = 4
#: Seconds of the symbolic search's first slice (after the probes, before the main
#: search), and its share of the main search's elapsed time after that.
_SYMBOLIC_FIRST = 0.5
_SYMBOLIC_SHARE = 0.25
#: The most of the time the symbolic search takes, while it finds markings
#: ``_SYMBOLIC_LEAD`` times as fast as the explicit searches store them (then it is the
#: likelier to finish first).
_SYMBOLIC_MOST = 0.9
_SYMBOLIC_LEAD = 10.0
#: The share of a timeout the fullest deadlock reduction gets before the agglomeration
#: of sequences alone is tried (see reduced_deadlock).
_FIRST_REDUCTION = 0.5

Proof = Callable[[Net, float | None], Result | None]


def _proof(module: str, name: str) -> Proof:
    """The structural proof ``petriflow.check.<module>.<name>``, imported when it is first
    tried: z3 is behind it, and a check that a probe decides does not wait for z3 to load."""

    def attempt(net: Net, timeout: float | None) -> Result | None:
        prove = getattr(importlib.import_module(f"petriflow.check.{module}"), name)
        answer: Result | None = prove(net, timeout=timeout)
        return answer

    return attempt


class _Decided(Exception):
    """Raised from a tick to stop the main search: another method decided."""

    def __init__(self, result: Result) -> None:
        super().__init__(result.verdict.value)
        self.result = result


@dataclass(frozen=True, slots=True)
class Methods:
    """The methods a deadlock check may run (``por``: stubborn sets, ``dfs``: the
    depth-first search, ``structural``: z3 proofs, ``symbolic``: BDDs), whether it shows
    progress, and whom it tells of a violation as soon as one is found (``on_found``)."""

    por: bool = True
    dfs: bool = True
    structural: bool = False
    symbolic: bool = True
    progress: bool | None = None
    on_found: Callable[[Result], None] | None = None
    #: Told, without an argument, the moment a violation is found, before it is
    #: shortened (the time to the verdict, ``details["found_after"]``).
    seen: Callable[[], None] | None = None


class _Clock:
    """The one deadline of a check."""

    def __init__(self, timeout: float | None) -> None:
        self.start = time.monotonic()
        self.end = None if timeout is None else self.start + timeout

    def left(self) -> float | None:
        return None if self.end is None else max(0.0, self.end - time.monotonic())

    def elapsed(self) -> float:
        return time.monotonic() - self.start

    def deadline(self, seconds: float | None) -> float | None:
        """``seconds`` from now (``None``: no end), at the latest the check's end."""
        deadline = None if seconds is None else time.monotonic() + seconds
        if self.end is not None:
            deadline = self.end if deadline is None else min(deadline, self.end)
        return deadline

    def slice(self, seconds: float, share: float) -> float:
        """``seconds``, or ``share`` of what is left if that is less."""
        left = self.left()
        return seconds if left is None else max(1e-3, min(seconds, share * left))


class _Structural:
    """Structural proofs tried in turn; one given up as inapplicable is not asked again."""

    def __init__(self, proofs: list[tuple[str, Proof]]) -> None:
        self.todo = list(proofs)
        self.timeouts = {name: _FIRST_PROOF for name, _ in proofs}
        #: What each attempt last cost: z3 bounds its search, not the building of the query.
        self.costs = {name: 0.0 for name, _ in proofs}
        self.spent = 0.0

    def next_cost(self) -> float:
        """The least time the next attempt is expected to take."""
        return min(max(self.timeouts[n], self.costs[n]) for n, _ in self.todo)

    @property
    def done(self) -> bool:
        return not self.todo

    def attempt(self, net: Net, limit: float | None, runs: list[Run]) -> Result | None:
        """Try each remaining proof once (z3 bounded by ``limit``, else its own timeout)."""
        for name, proof in list(self.todo):
            answer = self._try(net, name, proof,
                               self.timeouts[name] if limit is None else limit, runs)
            if answer is not None:
                return answer
        return None

    def escalate(self, net: Net, limit: float, runs: list[Run]) -> Result | None:
        """Try the remaining proofs in rounds, z3 bounded by ``_FIRST_ROUND`` seconds in the
        first and twice as long in each next, up to ``limit``; a proof left alone gets
        ``limit`` at once.  One proof that z3 cannot finish then does not starve one it
        would finish in milliseconds (person following: the siphon-trap query runs out at
        any timeout, the state equation answers in 0.05 s)."""
        timeout = min(_FIRST_ROUND, limit)
        while self.todo:
            given: dict[str, float] = {}
            for name, proof in list(self.todo):
                given[name] = limit if len(self.todo) == 1 else timeout
                answer = self._try(net, name, proof, given[name], runs)
                if answer is not None:
                    return answer
            if all(given.get(name, 0.0) >= limit for name, _ in self.todo):
                return None  # each left ran out its limit
            timeout = min(2 * timeout, limit)
        return None

    def _try(self, net: Net, name: str, proof: Proof, timeout: float,
             runs: list[Run]) -> Result | None:
        """One attempt of one proof under a z3 ``timeout``, recorded in ``runs``."""
        started = time.monotonic()
        answer = proof(net, timeout)
        took = time.monotonic() - started
        self.spent += took
        self.costs[name] = took
        if answer is not None:
            runs.append(Run(answer.stats.method, took, "holds"))
            return answer
        # z3 keeps to its timeout, so a quicker "no" is a definite one.
        timed_out = took >= 0.9 * timeout
        runs.append(Run(f"structural:{name}", took, "stopped" if timed_out else "no proof"))
        if timed_out:
            self.timeouts[name] = max(self.timeouts[name], 2 * timeout)
        else:
            self.todo.remove((name, proof))
        return None


class _Portfolio:
    """One check of one net: the methods, their shares and what each found."""

    def __init__(
        self,
        net: Net,
        name: str,
        budget: Budget,
        clock: _Clock,
        dfs: DepthFirst | None,
        structural: _Structural | None,
        on_found: Callable[[Result], None] | None,
        symbolic: SymbolicSearch | None = None,
        seen: Callable[[], None] | None = None,
    ) -> None:
        self.net = net
        self.seen = seen
        self.symbolic = symbolic
        self.name = name
        self.budget = budget
        self.clock = clock
        self.dfs = dfs
        self.structural = structural
        self.on_found = on_found
        self.runs: list[Run] = []
        self.small = len(net.places) + len(net.transitions) <= _SMALL
        self.dfs_seconds = 0.0 if dfs is None else dfs.seconds  # it may have run already
        #: Where in :attr:`runs` the depth-first search's run goes: where it first ran.
        self.dfs_index: int | None = 0 if dfs is not None and dfs.seconds else None
        #: A violation found by a method whose trace need not be shortest.
        self.found: Result | None = None
        self.found_at = 0.0
        self.notified = False
        self.main_start = 0.0
        self.others_before_main = 0.0
        self.main_is_full = False
        self.main_states = 0
        #: Without a timeout, how long a violation found is shortened (see _shorten_limit).
        self.shorten_limit = _SHORTEN

    # -- the depth-first search --------------------------------------------------------

    def run_dfs(self, seconds: float | None = None, probe: bool = False) -> Result | None:
        """Give the depth-first search ``seconds`` (``None``: until it stops); its answer.
        A ``probe`` gets the probe's markings and seconds instead (:func:`_dfs_probe`)."""
        dfs = self.dfs
        if dfs is None:
            return None
        if dfs.done:  # a probe may find it decided already: an unsafe initial marking
            return self.dfs_answer() if probe else None
        if self.dfs_index is None:
            self.dfs_index = len(self.runs)
        before = dfs.seconds
        if probe:
            _dfs_probe(dfs, self.clock)
        else:
            dfs.run(self.clock.deadline(seconds))
        self.dfs_seconds += dfs.seconds - before
        return self.dfs_answer()

    def catch_up(self) -> Result | None:
        """Before a method of the probes' sequence (the reduced probe, a large net's
        structural proofs, the symbolic search's first slice): the depth-first search's
        share of the time the check took so far, as the main search's ticks give it
        (``_DFS_SHARE`` and its first ``_DFS_GRACE`` seconds on top), and its answer.
        Without it a deep violation waited for every proof to run out first."""
        if self.dfs is None or self.dfs.done:
            return None
        spent = self.clock.elapsed()
        owed = _DFS_SHARE * spent + min(spent, _DFS_GRACE) - self.dfs_seconds
        return self.run_dfs(owed) if owed > _LEAST_SLICE else None

    def dfs_answer(self) -> Result | None:
        dfs = self.dfs
        if dfs is None:
            return None
        stats = Stats(dfs.states, dfs.edges, dfs.seconds, dfs.peak_bytes, dfs.method)
        if dfs.trace is not None:
            return Result(self.name, Verdict.VIOLATED, stats, trace=dfs.trace,
                          details={"shortest": False}, shortest=False)
        if dfs.complete:
            return Result(self.name, Verdict.HOLDS, stats)
        return None

    def record_dfs(self, outcome: str) -> None:
        """Record the depth-first search's run (all its slices), in :attr:`runs` where
        it first ran."""
        dfs = self.dfs
        if dfs is None:
            raise AssertionError("no depth-first search ran")
        at = len(self.runs) if self.dfs_index is None else self.dfs_index
        self.runs.insert(at, Run(dfs.method, self.dfs_seconds, outcome, dfs.states))

    def dfs_stopped(self) -> None:
        """Record the depth-first search's run, if one ran, as stopped short."""
        if self.dfs is not None:
            self.record_dfs("stopped")

    def finder_ran(self) -> None:
        """Record the run of the search that found :attr:`found` (the symbolic search's
        run is recorded when it ends), and the depth-first search's if it did not."""
        if self.found is not None and self.found.stats.method == "symbolic":
            self.dfs_stopped()
        else:
            self.record_dfs("violated")
        self.symbolic_stopped()

    # -- the symbolic search -----------------------------------------------------------

    def run_symbolic(self, seconds: float | None) -> Result | None:
        """Give the symbolic search ``seconds`` (``None``: until it ends); its answer,
        recorded in :attr:`runs` once it has ended."""
        sym = self.symbolic
        if sym is None or sym.done:
            return None
        deadline = self.clock.deadline(seconds)
        if not sym.run(deadline):
            return None
        if sym.missing:
            self.runs.append(Run("symbolic", 0.0, "not installed"))
            return None
        answer = self.symbolic_answer()
        if answer is None:
            self.runs.append(Run("symbolic", sym.seconds, "stopped", sym.space().states))
        else:  # its stats hold the count already (the space fires its witnesses to make)
            self.runs.append(Run("symbolic", sym.seconds, answer.verdict.value,
                                 answer.stats.states))
        return answer

    def symbolic_answer(self) -> Result | None:
        """The ended symbolic search's answer to this check, if it has one: deadlock
        freedom needs the whole space (it covers only 1-safe firings), 1-safety is
        decided either way."""
        sym = self.symbolic
        if sym is None or not sym.done:
            return None
        space = sym.space()
        stats = Stats(space.states, 0, space.seconds, 0, "symbolic")
        if self.name == "deadlock":
            if space.deadlock is not None:
                return Result("deadlock", Verdict.VIOLATED, stats, trace=space.deadlock,
                              details={"shortest": False}, shortest=False)
            return Result("deadlock", Verdict.HOLDS, stats) if space.complete else None
        if space.unsafe is not None:
            place = _fullest_place(self.net, space.unsafe.final)
            return Result("safe", Verdict.VIOLATED, stats, trace=space.unsafe,
                          details={"k": 1, "place": place, "shortest": False},
                          shortest=False)
        return Result("safe", Verdict.HOLDS, stats) if space.complete else None

    def symbolic_stopped(self) -> None:
        """Record a symbolic search that did not end (once the check is over)."""
        sym = self.symbolic
        if sym is not None and not sym.done:
            self.runs.append(Run("symbolic", sym.seconds, "stopped", sym.space().states))
            sym.close()

    def structural_proof(self, seconds: float) -> Result | None:
        """The structural proofs, once the probes have not decided (the state space is
        not tiny).  On a small net they get up to 2 s of z3 each and at most a quarter of
        the time left; on a larger one up to ``seconds`` each and at most half the time
        left: on a compiled robot graph they are what answers (the state space is
        astronomic); the searches get the rest."""
        if self.structural is None or self.structural.done:
            return None
        limit = (self.clock.slice(2.0, 0.25) if self.small
                 else self.clock.slice(seconds, 0.5))
        proof = self.structural.escalate(self.net, limit, self.runs)
        if proof is not None:
            self.dfs_stopped()
        return proof

    # -- the tick between chunks of the main search ------------------------------------

    def _others(self) -> float:
        """The seconds the methods beside the main search have run."""
        return (self.dfs_seconds + (self.structural.spent if self.structural else 0.0)
                + (self.symbolic.seconds if self.symbolic else 0.0))

    def start_main(self) -> None:
        """The main search starts now."""
        self.main_start = time.monotonic()
        self.others_before_main = self._others()

    def _rates(self, main_states: int, spent: float) -> tuple[float, float, float]:
        """Markings per second the main, the depth-first and the symbolic search find
        (0 for one that has not run).  The wall time since the main search started holds
        the other methods' slices too (not those before it started)."""
        others = self._others() - self.others_before_main
        main = main_states / max(spent - others, 1e-6)
        dfs, sym = self.dfs, self.symbolic
        own = dfs.states / dfs.seconds if dfs is not None and dfs.seconds > 0 else 0.0
        symbolic = (sym.found_estimate() / sym.seconds
                    if sym is not None and sym.seconds > 0 else 0.0)
        return main, own, symbolic

    def share(self, main_states: int, spent: float) -> float:
        """The depth-first search's share of the time: ``_DFS_SHARE``, or more (up to
        ``_DFS_MOST``) while it stores markings faster than the other searches, as on a
        reduced space that is one long narrow path, where levels hold a marking or two."""
        if self.dfs is None or self.dfs.seconds <= 0 or spent <= 0:
            return _DFS_SHARE
        main, own, sym = self._rates(main_states, spent)
        total = main + own + sym
        return min(_DFS_MOST, max(_DFS_SHARE, own / total if total else 0.0))

    def symbolic_share(self, main_states: int, spent: float) -> float:
        """The symbolic search's share: ``_SYMBOLIC_SHARE``, or ``_SYMBOLIC_MOST`` while
        it finds markings ``_SYMBOLIC_LEAD`` times as fast as the other searches
        together, as where parts of the net run side by side and their markings
        multiply.  (At rates alike neither is the likelier to finish first: its cost
        grows with its diagrams, not with the markings, so the explicit searches keep
        the most of the time.)"""
        if self.symbolic is None or self.symbolic.seconds <= 0 or spent <= 0:
            return _SYMBOLIC_SHARE
        main, dfs, own = self._rates(main_states, spent)
        return _SYMBOLIC_MOST if own >= _SYMBOLIC_LEAD * (main + dfs) else _SYMBOLIC_SHARE

    def tick(self, main_states: int) -> None:
        self.main_states = main_states
        now = time.monotonic()
        if self.found is not None:
            if (not self.notified and self.on_found is not None
                    and now - self.found_at > _NOTIFY_AFTER):
                self.notified = True
                self.on_found(self.found)
            if self.clock.end is None and now - self.found_at > self.shorten_limit:
                raise _Decided(self.found)
            return
        spent = now - self.main_start
        if self.dfs is not None and not self.dfs.done:
            share = self.share(main_states, spent)
            owed = share * spent + min(spent, _DFS_GRACE) - self.dfs_seconds
            if owed > _LEAST_SLICE:
                answer = self.run_dfs(owed)
                if answer is not None:
                    self.decided(answer)
        if self.symbolic is not None and not self.symbolic.done:
            owed = self.symbolic_share(main_states, spent) * spent - self.symbolic.seconds
            if owed > _LEAST_SLICE:
                answer = self.run_symbolic(owed)
                if answer is not None:
                    self.decided(answer)
        if self.structural is not None and not self.structural.done:
            owed = _STRUCTURAL_SHARE * spent - self.structural.spent
            if owed >= self.structural.next_cost():
                proof = self.structural.attempt(self.net, None, self.runs)
                if proof is not None:
                    raise _Decided(proof)

    def hold(self, found: Result) -> None:
        """A violation was found whose trace is to be shortened."""
        self.found = found
        self.found_at = time.monotonic()
        if self.seen is not None:
            self.seen()

    def decided(self, answer: Result) -> None:
        """Another method decided during the main search."""
        if answer.holds or not self.main_is_full:
            raise _Decided(answer)
        # The main search is the full breadth-first one: it goes on, as the shortening.
        self.hold(answer)
        self.shorten_limit = max(_SHORTEN, _SHORTEN_FACTOR * self.clock.elapsed())


def in_whole_budget(result: Result, budget: Budget) -> Result:
    """``result``, its reason naming the caller's ``max_memory`` where a search stopped on
    the share of it the portfolio gave that search."""
    total = budget.max_memory
    reason = result.reason
    if total is None or reason is None or "max_memory=" not in reason or \
            f"max_memory={total} " in reason:
        return result
    return replace(result, reason=f"{reason} (the breadth-first searches' share of "
                                  f"max_memory={total} bytes: the depth-first search may "
                                  f"hold 1/{_DFS_MEMORY} of it)")


def _merge_runs(result: Result, runs: list[Run]) -> Result:
    return replace(result, runs=tuple(runs))


def _shorten(
    p: _Portfolio,
    found: Result,
    run_full: Callable[[Budget, Callable[[int], None] | None], Search],
    witness: Callable[[Search], Trace | None],
) -> Result:
    """Replace ``found``'s trace by a shortest one, within the time left."""
    if found.trace is None:
        raise AssertionError("only a violation with a trace is shortened")
    p.hold(found)
    if not found.trace.transitions:  # the initial marking: no trace is shorter
        return _merge_runs(replace(found, shortest=True,
                                   details=dict(found.details, shortest=True)), p.runs)
    p.shorten_limit = max(_SHORTEN, _SHORTEN_FACTOR * p.clock.elapsed())
    left = p.clock.left()
    if left is not None and left <= 0:
        return _merge_runs(found, p.runs)
    if left is None:
        left = p.shorten_limit
    # A dead marking at depth d shows when level d is expanded: d + 1 levels.
    budget = Budget(p.budget.max_states, left, p.budget.max_memory, len(found.trace) + 1)
    started = time.monotonic()
    s = run_full(budget, p.tick)
    trace = witness(s)
    took = time.monotonic() - started
    if trace is not None:
        p.runs.append(Run("explicit", took, "shortened", s.states))
        return _merge_runs(Result(p.name, Verdict.VIOLATED, _stats(s), trace=trace,
                                  details=dict(found.details, shortest=True),
                                  shortest=True), p.runs)
    if s.complete or (s.reason is not None and "max_depth" in s.reason):
        raise AssertionError(f"the breadth-first search found no witness within the "
                             f"{len(found.trace)} steps of the one found")
    p.runs.append(Run("explicit", took, "stopped", s.states))
    return _merge_runs(replace(found, reason=s.reason), p.runs)


def _depth_first_memory(budget: Budget) -> int | None:
    """The memory the depth-first search may hold: ``1 / _DFS_MEMORY`` of the budget."""
    return (budget.max_memory or 0) // _DFS_MEMORY or None


def _breadth_first_share(budget: Budget, dfs: DepthFirst | None) -> Budget:
    """The budget of the breadth-first searches: the memory the depth-first one may not
    hold (it holds at most ``1 / _DFS_MEMORY`` of it)."""
    if dfs is None or dfs.max_memory is None or budget.max_memory is None:
        return budget
    return replace(budget, max_memory=max(1, budget.max_memory - dfs.max_memory))


def _more(clock: _Clock) -> float | None:
    """How long the depth-first search goes on after the main search stopped on a budget
    other than time: the time left, or without a timeout as long again as the check took
    so far (at least ``_GO_ON`` seconds), so that it ends."""
    return clock.left() if clock.end is not None else max(clock.elapsed(), _GO_ON)


def _symbolic(net: Net, budget: Budget, wanted: bool,
              allowed: Callable[[IntArray], IntArray] | None,
              deadlock: bool) -> SymbolicSearch | None:
    """The symbolic search of a check, when it is wanted, the net can be 1-safe at all
    (its initial marking is) and the memory budget leaves CUDD its least (it gets the
    depth-first search's share).  ``deadlock``: the check is for deadlocks (else the
    search looks for none).  Whether CUDD is installed is asked when it first runs."""
    memory = None if budget.max_memory is None else budget.max_memory // _DFS_MEMORY
    if not wanted or not net.initial.is_safe() \
            or (memory is not None and memory < LEAST_MEMORY):
        return None
    return SymbolicSearch(net, max_memory=memory, max_states=budget.max_states,
                          allowed=allowed, stop_at_deadlock=deadlock, deadlocks=deadlock)


def _check_trace(net: Net, trace: Trace) -> None:
    if fire_sequence(net, trace.transitions) != trace.final:
        raise AssertionError(f"the witness of net {net.name!r} does not fire to its marking")


# -- deadlocks -------------------------------------------------------------------------


def _probe_reduction(
    net: Net, terminal: Callable[[Marking], bool] | None, clock: _Clock, budget: Budget,
    full: Search, runs: list[Run],
) -> Result | bool:
    """Whether stubborn sets thin the space enough to pay for their cost per marking.

    ``full`` is the full search's probe; the reduced search runs on as many markings (at
    most ``_REDUCED_PROBE_STATES``), and is chosen when it got at least ``_THINNER`` times as deep
    on as many markings: its levels are then that much narrower.  A probe that decides
    (a small reduced space) answers instead.
    """
    started = time.monotonic()
    # on as many markings as the full probe stored, at most _REDUCED_PROBE_STATES: the
    # pure-Python reduced search needs longer for them, but a count, not a time, keeps
    # the choice the same on a loaded machine (at most _PROBE_LONGEST seconds)
    reduced = reduced_search(net, terminal=terminal,
                             max_states=max(1, min(full.states, _REDUCED_PROBE_STATES)),
                             timeout=clock.slice(_PROBE_LONGEST, _PROBE_SHARE),
                             max_memory=budget.max_memory)
    runs.append(Run("explicit+por", time.monotonic() - started,
                    "stopped" if reduced.inconclusive else reduced.verdict.value,
                    reduced.stats.states))
    if not reduced.inconclusive:
        return reduced
    depth = reduced.details.get("levels")
    # The full search's depth on as many markings as the reduced one stored.
    full_depth = int(np.searchsorted(np.asarray(full.offsets), reduced.stats.states))
    return isinstance(depth, int) and depth >= _THINNER * max(1, full_depth)


def _deadlock_dfs(net: Net, terminal: Callable[[Marking], bool] | None, budget: Budget,
                  methods: Methods) -> DepthFirst | None:
    """The depth-first search for a deadlock that ``methods`` allow, if they allow one."""
    if not methods.dfs:
        return None
    return DepthFirst(net, "deadlock", terminal=terminal, reduced=methods.por,
                      max_states=budget.max_states, max_memory=_depth_first_memory(budget))


def depth_first_probe(net: Net, terminal: Callable[[Marking], bool] | None, budget: Budget,
                      methods: Methods) -> DepthFirst | None:
    """The depth-first probe on ``net`` itself, before a reduction is computed (a few
    milliseconds, even on a large net), if ``methods`` allow the search: for
    :func:`check_deadlock_portfolio` to report where it decided (a small reduced space, a
    shallow deadlock), and to go on with where ``net`` is checked unreduced."""
    search_dfs = _deadlock_dfs(net, terminal, budget, methods)
    if search_dfs is not None:
        _dfs_probe(search_dfs, _Clock(budget.timeout))
    return search_dfs


def _dfs_probe(dfs: DepthFirst, clock: _Clock) -> None:
    """Run the depth-first probe.  Along stubborn sets: ``_DFS_PROBE_STATES`` markings
    whatever the clock says (at most ``_PROBE_LONGEST`` seconds), then, while the sets
    keep at most ``_THIN_SETS`` of the transitions enabled, ``_DFS_PROBE`` seconds more:
    a search whose sets reduce little is a slower copy of the full one, and the full
    probe that follows settles its space sooner (Raft-PT-02: 7,381 markings in 6 ms,
    against 25 us a marking along its sets); one whose sets are thin is walking a far
    narrower space, where a deadlock a few hundred steps deep is in reach (DeepDeadlock:
    522 markings).  The choice counts markings and transitions, not seconds, so a loaded
    machine makes the same one.  Without stubborn sets ``_PROBE_STATES`` markings and
    ``_PROBE`` seconds."""
    latest = clock.deadline(_PROBE_LONGEST)
    if not dfs.reduced:
        dfs.run(clock.deadline(clock.slice(_PROBE, _PROBE_SHARE)),
                (_PROBE_STATES, latest if latest is not None else 0.0))
        return
    started = time.monotonic()
    dfs.run(started, (_DFS_PROBE_STATES, latest if latest is not None else 0.0))
    if not dfs.done and dfs.followed_sum <= _THIN_SETS * dfs.enabled_sum:
        left = clock.slice(_DFS_PROBE, _PROBE_SHARE) - (time.monotonic() - started)
        if left > 0:
            dfs.run(clock.deadline(left))


def check_deadlock_portfolio(
    net: Net,
    *,
    mask: Callable[[IntArray], IntArray],
    terminal: Callable[[Marking], bool] | None,
    budget: Budget,
    methods: Methods,
    probed: DepthFirst | None = None,
) -> Result:
    """Decide deadlock freedom with the ``methods`` allowed, under ``budget``; ``probed``
    is a depth-first search of ``net`` that already ran (:func:`depth_first_probe`): it
    goes on where it stopped."""
    por, structural = methods.por, methods.structural
    progress, on_found = methods.progress, methods.on_found
    clock = _Clock(budget.timeout)
    proofs: list[tuple[str, Proof]] = [
        ("siphon-trap", _proof("structural", "prove_deadlock_free")),
        ("state-equation", _proof("_linear", "prove_deadlock_free_by_state_equation")),
    ]
    search_dfs = probed or _deadlock_dfs(net, terminal, budget, methods)
    budget = _breadth_first_share(budget, search_dfs)
    p = _Portfolio(net, "deadlock", budget, clock, search_dfs,
                   _Structural(proofs) if structural else None, on_found,
                   _symbolic(net, budget, methods.symbolic,
                             mask if terminal is not None else None,
                             True), methods.seen)

    def full(b: Budget, tick: Callable[[int], None] | None) -> Search:
        return search(net, b, progress=progress, deadlock=mask, cover=True, tick=tick)

    def dead(s: Search) -> Trace | None:
        if s.hit is None or s.hit.kind != "deadlock":
            return None
        trace = Trace(net, tuple(s.trace(s.hit.level, s.hit.index)),
                      s.marking(s.hit.level, s.hit.index))
        return trace

    def violated(answer: Result) -> Result:
        if answer.trace is None:
            raise AssertionError("a deadlock comes with its trace")
        _check_trace(net, answer.trace)
        return _shorten(p, answer, full, dead)

    if not por and p.dfs is None and p.structural is None and p.symbolic is None:
        # One method alone: no probes.
        s = full(budget, None)
        trace = dead(s)
        outcome = ("violated" if trace is not None else "holds" if s.complete
                   else "stopped")
        p.runs.append(Run("explicit", s.seconds, outcome, s.states))
        verdict = (Verdict.VIOLATED if trace is not None else Verdict.HOLDS if s.complete
                   else Verdict.INCONCLUSIVE)
        return _merge_runs(Result("deadlock", verdict, _stats(s), trace=trace,
                                  reason=None if verdict is not Verdict.INCONCLUSIVE
                                  else s.reason,
                                  shortest=True if trace is not None else None), p.runs)
    # A depth-first probe finds a deadlock of a small space first (or sees the whole
    # space); then a full search of a few milliseconds settles small spaces, with a
    # shortest trace.
    def dfs_decided(answer: Result) -> Result:
        p.record_dfs(answer.verdict.value)
        return _merge_runs(answer, p.runs) if answer.holds else violated(answer)

    if p.dfs is not None:
        answer = p.run_dfs(probe=True)
        if answer is not None:
            return dfs_decided(answer)
    started = time.monotonic()
    first = full(Budget(budget.max_states, clock.slice(_PROBE_LONGEST, _PROBE_SHARE),
                        budget.max_memory, settle_states=_PROBE_STATES,
                        settle_timeout=clock.slice(_PROBE, _PROBE_SHARE)), None)
    trace = dead(first)
    took = time.monotonic() - started
    if trace is not None or first.complete:
        p.dfs_stopped()  # the depth-first probe ran first
        p.runs.append(Run("explicit", took, "holds" if trace is None else "violated",
                          first.states))
        verdict = Verdict.HOLDS if trace is None else Verdict.VIOLATED
        return _merge_runs(Result("deadlock", verdict, _stats(first), trace=trace,
                                  shortest=None if trace is None else True), p.runs)
    p.runs.append(Run("explicit", took, "stopped", first.states))
    if p.small:  # before the reduced probe: on a small net z3 answers in milliseconds
        proof = p.structural_proof(_LARGE_DEADLOCK_PROOF)
        if proof is not None:
            return _merge_runs(proof, p.runs)
    # Before each method that follows, the depth-first search catches up on its share.
    if (answer := p.catch_up()) is not None:
        return dfs_decided(answer)
    reduces = False
    if por:
        probe = _probe_reduction(net, terminal, clock, budget, first, p.runs)
        if isinstance(probe, Result):
            p.dfs_stopped()
            return _merge_runs(probe, p.runs) if probe.holds else violated(probe)
        reduces = probe
        if (answer := p.catch_up()) is not None:
            return dfs_decided(answer)
    if not p.small:
        proof = p.structural_proof(_LARGE_DEADLOCK_PROOF)
        if proof is not None:
            return _merge_runs(proof, p.runs)
        if (answer := p.catch_up()) is not None:
            return dfs_decided(answer)
    answer = p.run_symbolic(clock.slice(_SYMBOLIC_FIRST, _PROBE_SHARE))
    if answer is not None:
        p.dfs_stopped()
        return _merge_runs(answer, p.runs) if answer.holds else violated(answer)
    p.start_main()
    left = clock.left()
    main_budget = Budget(budget.max_states, left if left is None else max(left, 1e-3),
                         budget.max_memory, budget.max_depth)
    try:
        if reduces:
            main = reduced_search(
                net, terminal=terminal, max_states=budget.max_states, timeout=main_budget.timeout,
                max_memory=budget.max_memory, tick=p.tick)
            if not main.inconclusive:
                p.symbolic_stopped()
            outcome = main.verdict.value if not main.inconclusive else "stopped"
            p.runs.append(Run("explicit+por", time.monotonic() - p.main_start, outcome,
                              main.stats.states))
            if main.holds:
                p.dfs_stopped()
                return _merge_runs(main, p.runs)
            if main.violated:
                p.dfs_stopped()
                return violated(main)
            stopped_reason = main.reason
            main_result: Result | None = main
        else:
            p.main_is_full = True
            s = full(main_budget, p.tick)
            trace = dead(s)
            took = time.monotonic() - p.main_start
            if p.found is not None or trace is not None or s.complete:
                p.symbolic_stopped()
            if p.found is not None:
                # Another search found a deadlock; this one went on to shorten it.
                p.finder_ran()
                if trace is not None:
                    p.runs.append(Run("explicit", took, "shortened", s.states))
                    return _merge_runs(Result("deadlock", Verdict.VIOLATED, _stats(s),
                                              trace=trace, shortest=True), p.runs)
                p.runs.append(Run("explicit", took, "stopped", s.states))
                return _merge_runs(replace(p.found, reason=s.reason), p.runs)
            if trace is not None:
                p.runs.append(Run("explicit", took, "violated", s.states))
                p.dfs_stopped()
                return _merge_runs(Result("deadlock", Verdict.VIOLATED, _stats(s), trace=trace,
                                          shortest=True), p.runs)
            if s.complete:
                p.runs.append(Run("explicit", took, "holds", s.states))
                p.dfs_stopped()
                return _merge_runs(Result("deadlock", Verdict.HOLDS, _stats(s)), p.runs)
            p.runs.append(Run("explicit", took, "stopped", s.states))
            stopped_reason = s.reason
            main_result = Result("deadlock", Verdict.INCONCLUSIVE, _stats(s), reason=s.reason)
    except _Decided as stop:
        took = time.monotonic() - p.main_start
        answer = stop.result
        if answer is p.found:
            # The shortening ran out of the time it gets without a timeout.
            p.finder_ran()
            p.runs.append(Run("explicit", took, "stopped", p.main_states))
            return _merge_runs(replace(answer, reason=f"the breadth-first search for a "
                                       f"shorter trace stopped after {took:.1f} s"), p.runs)
        p.runs.append(Run("explicit+por" if reduces else "explicit", took, "stopped",
                          p.main_states))
        if answer.stats.method.startswith("structural:") or answer.stats.method == "symbolic":
            p.dfs_stopped()
            p.symbolic_stopped()
            if answer.stats.method.startswith("structural:") or answer.holds:
                return _merge_runs(answer, p.runs)
            return violated(answer)
        p.symbolic_stopped()
        p.record_dfs(answer.verdict.value)
        return _merge_runs(answer, p.runs) if answer.holds else violated(answer)
    # The main search stopped on a budget: the symbolic and the depth-first search may
    # still decide.
    if p.symbolic is not None and not p.symbolic.done and (clock.left() is None
                                                         or clock.left()):
        answer = p.run_symbolic(_more(clock))
        if answer is not None:
            p.dfs_stopped()
            return _merge_runs(answer, p.runs) if answer.holds else violated(answer)
    p.symbolic_stopped()
    if p.dfs is not None and not p.dfs.done and (clock.left() is None or clock.left()):
        answer = p.run_dfs(_more(clock))
        if answer is not None:
            p.record_dfs(answer.verdict.value)
            return _merge_runs(answer, p.runs) if answer.holds else violated(answer)
    p.dfs_stopped()
    if main_result is None:
        raise AssertionError("the main search left no answer")
    return _merge_runs(replace(main_result, reason=stopped_reason), p.runs)


# -- 1-safety and bounds ---------------------------------------------------------------


def check_safe_portfolio(
    net: Net,
    *,
    full_check: Callable[[Budget, Callable[[int], None] | None], Result],
    budget: Budget,
    dfs: bool,
    structural: bool,
    symbolic: bool = True,
) -> Result:
    """Decide 1-safety: the invariant proof, a depth-first search, the symbolic search
    and ``full_check`` (the breadth-first search, which also shortens) under
    ``budget``."""
    clock = _Clock(budget.timeout)
    proofs: list[tuple[str, Proof]] = [("invariant", _proof("structural", "prove_safe"))]
    search_dfs = DepthFirst(net, "bound", k=1, max_states=budget.max_states,
                            max_memory=_depth_first_memory(budget)
                            ) if dfs else None
    budget = _breadth_first_share(budget, search_dfs)
    p = _Portfolio(net, "safe", budget, clock, search_dfs,
                   _Structural(proofs) if structural else None, None,
                   _symbolic(net, budget, symbolic, None, False))
    found: Result | None = None
    if p.dfs is not None:
        answer = p.run_dfs(probe=True)
        if answer is not None:
            p.record_dfs(answer.verdict.value)
            if answer.holds:
                return _merge_runs(replace(answer, property="safe"), p.runs)
            if answer.trace is not None:
                _check_trace(net, answer.trace)
                if not answer.trace.transitions:  # the initial marking: no shorter trace
                    place = _fullest_place(net, answer.trace.final)
                    return _merge_runs(replace(answer, property="safe", shortest=True,
                                               details={"k": 1, "place": place,
                                                        "shortest": True}), p.runs)
            found = answer
    if found is None:
        proof = p.structural_proof(_LARGE_SAFE_PROOF)
        if proof is not None:
            return _merge_runs(proof, p.runs)
        answer = p.run_symbolic(clock.slice(_SYMBOLIC_FIRST, _PROBE_SHARE))
        if answer is not None and answer.holds:
            p.dfs_stopped()
            return _merge_runs(answer, p.runs)
        if answer is not None and answer.trace is not None:
            _check_trace(net, answer.trace)
            found = answer
    p.start_main()
    p.main_is_full = True
    if found is not None:
        p.found, p.found_at = found, time.monotonic()
    left = clock.left()
    main_budget = Budget(budget.max_states, left if left is None else max(left, 1e-3),
                         budget.max_memory, budget.max_depth)
    try:
        result = full_check(main_budget, p.tick)
    except _Decided as stop:
        p.runs.append(Run("explicit", time.monotonic() - p.main_start, "stopped"))
        method = stop.result.stats.method
        if p.dfs is not None:
            p.record_dfs("stopped" if method.startswith("structural:") or method == "symbolic"
                         else stop.result.verdict.value)
        p.symbolic_stopped()
        return _merge_runs(replace(stop.result, property="safe"), p.runs)
    took = time.monotonic() - p.main_start
    if result.inconclusive and p.found is None and p.symbolic is not None \
            and not p.symbolic.done and (clock.left() is None or clock.left()):
        answer = p.run_symbolic(_more(clock))
        if answer is not None and answer.holds:
            p.runs.append(Run("explicit", took, "stopped", result.stats.states))
            p.dfs_stopped()
            return _merge_runs(answer, p.runs)
        if answer is not None and answer.trace is not None:
            _check_trace(net, answer.trace)
            p.found = answer
    p.symbolic_stopped()
    found = found or p.found
    if result.inconclusive and found is not None and found.trace is not None:
        p.runs.append(Run("explicit", took, "stopped", result.stats.states))
        place = _fullest_place(net, found.trace.final)
        return _merge_runs(replace(found, property="safe", reason=result.reason,
                                   details={"k": 1, "place": place, "shortest": False}),
                           p.runs)
    if found is not None and result.violated:
        p.runs.append(Run("explicit", took, "shortened", result.stats.states))
        return _merge_runs(replace(result, shortest=True), p.runs)
    outcome = result.verdict.value if not result.inconclusive else "stopped"
    p.runs.append(Run("explicit", took, outcome, result.stats.states))
    if result.inconclusive and p.dfs is not None and not p.dfs.done:
        answer = p.run_dfs(_more(clock))
        if answer is not None:
            p.record_dfs(answer.verdict.value)
            if answer.holds:
                return _merge_runs(replace(answer, property="safe"), p.runs)
            if answer.trace is not None:
                _check_trace(net, answer.trace)
                place = _fullest_place(net, answer.trace.final)
                return _merge_runs(replace(answer, property="safe",
                                           details={"k": 1, "place": place,
                                                    "shortest": False}), p.runs)
    else:
        p.dfs_stopped()
    shortest = True if result.violated else None
    return _merge_runs(replace(result, shortest=shortest), p.runs)


# -- on a reduced net ------------------------------------------------------------------


def _lifted(
    net: Net,
    red: Reduction,
    inner: Result,
    clock: _Clock,
    budget: Budget,
    shorten: Callable[[Budget], tuple[Result | None, Run]],
) -> Result:
    """``inner`` (an answer on ``red.net``) as an answer on ``net``: the reduction in its
    details and runs, a violation's trace lifted to ``net`` (fired there) and shortened
    on ``net`` by ``shorten`` in the time left (without a timeout, ``_SHORTEN`` seconds
    or as long as the check took, whichever is longer)."""
    ran, details = _reduction_note(red, inner)
    if not inner.violated or inner.trace is None:
        return replace(inner, details=details, runs=(ran, *inner.runs))
    lifted = red.lift(inner.trace)
    _check_trace(net, lifted)
    left = clock.left()
    if left is None:
        left = max(_SHORTEN, _SHORTEN_FACTOR * clock.elapsed())
    runs = (ran, *inner.runs)
    if left > 0:
        shorter, run = shorten(Budget(budget.max_states, max(left, 1e-3), budget.max_memory,
                                      len(lifted) + 1))
        runs = (*runs, run)
        if shorter is not None and shorter.trace is not None \
                and len(shorter.trace) <= len(lifted):
            _check_trace(net, shorter.trace)
            return replace(inner, trace=shorter.trace, shortest=True, runs=runs,
                           details=dict(details, **{k: v for k, v in shorter.details.items()
                                                    if k != "shortest"}, shortest=True))
    details["shortest"] = False
    if inner.property == "safe":
        details["place"] = _fullest_place(net, lifted.final)
    return replace(inner, trace=lifted, shortest=False, details=details, runs=runs,
                   reason=inner.reason)


def _reduction_note(red: Reduction, inner: Result) -> tuple[Run, dict[str, object]]:
    """The run of the reduction, and ``inner``'s details with what it removed."""
    summary = red.summary()
    places, transitions = summary["places"], summary["transitions"]
    ran = Run("reduce", red.seconds, f"{places[0]}->{places[1]} places "  # type: ignore[index]
              f"{transitions[0]}->{transitions[1]} transitions")  # type: ignore[index]
    details = dict(inner.details, reduction=summary,
                   states_of="the reduced net (its reachable markings are fewer than the "
                             "original's: counts are not preserved)")
    return ran, details


def _time_left(budget: Budget, clock: _Clock, share: float = 1.0) -> Budget:
    left = clock.left()
    return replace(budget, timeout=None if left is None else max(share * left, 1e-3))


def reduced_deadlock(
    net: Net,
    *,
    mask: Callable[[IntArray], IntArray],
    terminal: Callable[[Marking], bool] | None,
    budget: Budget,
    methods: Methods,
    keep: tuple[str, ...] = (),
    delay: bool = True,
) -> Result | None:
    """Deadlock freedom decided on ``net`` reduced by the deadlock-preserving rules, or
    ``None`` when they remove nothing.  Terminal markings are judged on the original
    marking each reduced one stands for (:meth:`Reduction.expand`): the terminal places
    ``keep`` are kept by the agglomerations, and ``delay=False`` (a terminal predicate
    over whole markings) turns pre-agglomeration off."""
    from petriflow.check.reductions import DEADLOCK, reduce_net

    clock = _Clock(budget.timeout)
    red = reduce_net(net, DEADLOCK, keep=keep, delay=delay)
    if not red.removed_anything:
        return None
    first = _on_reduced(net, red, mask=mask, terminal=terminal, clock=clock,
                        budget=budget, share=_FIRST_REDUCTION if delay else 1.0,
                        methods=methods)
    if not first.inconclusive or not delay or (clock.left() is not None
                                               and clock.left() == 0):
        return first
    # Pre-agglomeration can hide from the stubborn sets which steps are independent (a
    # deep deadlock the depth-first search reaches at once on the original): the
    # agglomeration of sequences alone gets the time left.
    again = reduce_net(net, DEADLOCK, keep=keep, delay=False)
    if again.net == red.net or not again.removed_anything:
        return first
    second = _on_reduced(net, again, mask=mask, terminal=terminal, clock=clock,
                         budget=budget, share=1.0, methods=methods)
    return replace(second, runs=(*first.runs, *second.runs)) if not second.inconclusive \
        else replace(first, runs=(*first.runs, *second.runs))


def _on_reduced(
    net: Net,
    red: Reduction,
    *,
    mask: Callable[[IntArray], IntArray],
    terminal: Callable[[Marking], bool] | None,
    clock: _Clock,
    budget: Budget,
    share: float,
    methods: Methods,
) -> Result:
    """Deadlock freedom of ``net`` decided on ``red.net`` with ``share`` of the time left."""

    def reduced_mask(counts: IntArray) -> IntArray:
        return mask(red.expand_rows(counts))

    reduced_terminal: Callable[[Marking], bool] | None = None
    if terminal is not None:
        is_terminal = terminal

        def reduced_terminal(marking: Marking) -> bool:
            return is_terminal(red.expand(marking))

    report: Callable[[Result], None] | None = None
    if methods.on_found is not None:
        tell = methods.on_found

        def report(found: Result) -> None:
            lifted = red.lift(found.trace) if found.trace is not None else None
            tell(replace(found, trace=lifted))

    inner = check_deadlock_portfolio(
        red.net, mask=reduced_mask, terminal=reduced_terminal,
        budget=_time_left(budget, clock, share), methods=replace(methods, on_found=report))

    def shorten(b: Budget) -> tuple[Result | None, Run]:
        started = time.monotonic()
        s = search(net, b, progress=methods.progress, deadlock=mask, cover=True)
        took = time.monotonic() - started
        if s.hit is None or s.hit.kind != "deadlock":
            return None, Run("explicit", took, "stopped", s.states)
        trace = Trace(net, tuple(s.trace(s.hit.level, s.hit.index)),
                      s.marking(s.hit.level, s.hit.index))
        return (Result("deadlock", Verdict.VIOLATED, _stats(s), trace=trace),
                Run("explicit", took, "shortened", s.states))

    answer = _lifted(net, red, inner, clock, budget, shorten)
    if answer.trace is not None:
        final = np.asarray([list(answer.trace.final)], dtype=np.int64)
        if enabled(net, answer.trace.final) or mask(final)[0]:
            raise AssertionError(f"the lifted trace of net {net.name!r} does not end in a "
                                 f"dead marking that is not terminal")
    return answer


def reduced_safe(
    net: Net,
    *,
    budget: Budget,
    dfs: bool,
    structural: bool,
    progress: bool | None,
    symbolic: bool = True,
) -> Result | None:
    """1-safety decided on ``net`` reduced by the rules that keep it for every place, or
    ``None`` when they remove nothing."""
    from petriflow.check.properties import _bounded, _safe
    from petriflow.check.reductions import SAFE, reduce_net

    clock = _Clock(budget.timeout)
    red = reduce_net(net, SAFE)
    if not red.removed_anything:
        return None
    inner = _safe(red.net, _time_left(budget, clock), dfs, structural, progress, symbolic)
    return _lifted(net, red, inner, clock, budget,
                   _shorten_by(lambda b: _bounded(net, 1, "safe", b, progress)))


def reduced_invariant(
    net: Net,
    places: tuple[str, ...],
    label: str,
    budget: Budget,
    progress: bool | None,
    check_on: Callable[[Reduction], Callable[[int, IntArray], int | None]],
    check: Callable[[int, IntArray], int | None],
) -> Result | None:
    """A place invariant whose violations are closed upwards, decided on ``net`` reduced
    by the rules that keep coverability of ``places``, or ``None`` when they remove
    nothing.  ``check_on(red)`` picks out violating rows of ``red.net`` (judged on the
    markings of ``net`` they stand for), ``check`` those of ``net``."""
    from petriflow.check.properties import _invariant
    from petriflow.check.reductions import COVER, reduce_net

    clock = _Clock(budget.timeout)
    red = reduce_net(net, COVER, keep=places)
    if not red.removed_anything:
        return None
    inner = _invariant(red.net, check_on(red), label, _time_left(budget, clock), progress)
    answer = _lifted(net, red, inner, clock, budget,
                     _shorten_by(lambda b: _invariant(net, check, label, b, progress)))
    if answer.trace is not None and \
            check(0, np.asarray([list(answer.trace.final)], dtype=np.int64)) is None:
        raise AssertionError(f"the lifted trace of net {net.name!r} ends in a marking that "
                             f"satisfies {label}")
    return answer


def _shorten_by(find: Callable[[Budget], Result],
                ) -> Callable[[Budget], tuple[Result | None, Run]]:
    """The shortening of a lifted trace by ``find``, a breadth-first search of the
    original net within a budget (bounded by the lifted trace's length)."""

    def shorten(b: Budget) -> tuple[Result | None, Run]:
        started = time.monotonic()
        found = find(b)
        took = time.monotonic() - started
        if not found.violated or found.trace is None:
            return None, Run("explicit", took, "stopped", found.stats.states)
        return found, Run("explicit", took, "shortened", found.stats.states)

    return shorten


def reduced_dead_transitions(net: Net, find: Callable[[Net, float | None], Result],
                             timeout: float | None) -> Result | None:
    """Which transitions of ``net`` never fire, decided by ``find`` (a search reporting
    ``details["dead"]``, or ``["not_seen"]`` when inconclusive) on ``net`` reduced by
    the rules that keep whether each transition can fire, or ``None`` when they remove
    nothing.

    Post-agglomeration keeps it: the consumer fused onto a producer is enabled as soon as
    the producer has fired, so each original transition can fire exactly when a reduced
    transition standing for a sequence through it can; a transition the other rules
    remove (dead parts, a constant place it needs more of than it holds) never fires.
    Pre-agglomeration does not (a delayed transition may fire where no consumer of its
    output ever does), nor the removal of duplicates (the one dropped would be reported
    dead), so neither is applied.
    """
    from petriflow.check.reductions import DEADLOCK, RULES, duplicate_transitions, reduce_net

    rules = [r for r in RULES if r is not duplicate_transitions]
    red = reduce_net(net, DEADLOCK, delay=False, rules=rules)
    if not red.removed_anything:
        return None
    inner = find(red.net, None if timeout is None else max(timeout - red.seconds, 1e-3))
    key = "dead" if not inner.inconclusive else "not_seen"
    unseen = set(inner.details.get(key, ()))  # type: ignore[call-overload]
    fires = {u for t, steps in zip(red.net.transitions, red.steps, strict=True)
             if t.name not in unseen for u in steps}
    missing = [t.name for i, t in enumerate(net.transitions) if i not in fires]
    ran, details = _reduction_note(red, inner)
    details.pop(key, None)
    if missing and inner.inconclusive:
        return replace(inner, details=dict(details, not_seen=missing), runs=(ran, *inner.runs))
    # complete: what no reduced transition stands for never fires (removed as dead, or
    # only in sequences that never fire)
    return replace(inner, verdict=Verdict.VIOLATED if missing else Verdict.HOLDS,
                   details=dict(details, dead=missing), runs=(ran, *inner.runs),
                   reason=None)


def reduced_reversible(net: Net, budget: Budget, seconds: float | None) -> Result | None:
    """Reversibility of a 1-safe ``net`` decided by the symbolic search (``seconds`` of
    it at most) on ``net`` reduced by the rules that keep it, or ``None`` when CUDD is
    missing, the net is not 1-safe or the search does not end.

    Post-agglomeration keeps it: a run back to the initial marking (where the fused
    places are empty) can be reordered so that each consumer directly follows its
    producer, and a marking with a token waiting on a fused place reaches a stable one
    by firing the waiting consumer.  Dead parts, constant places and duplicates do not
    change the markings reached.  Pre-agglomeration is left out.
    """
    from petriflow.check.reductions import DEADLOCK, reduce_net
    from petriflow.check.symbolic import available, symbolic_explore

    if not net.initial.is_safe() or not available():
        return None
    red = reduce_net(net, DEADLOCK, delay=False)
    space = symbolic_explore(red.net, timeout=seconds, max_states=budget.max_states,
                             deadlocks=False, home=True)
    if not space.complete or space.home is None:
        return None
    stats = Stats(space.states, 0, space.seconds, 0, "symbolic")
    verdict = Verdict.HOLDS if space.home else Verdict.VIOLATED
    inner = Result("reversible", verdict, stats,
                   runs=(Run("symbolic", space.seconds, verdict.value, space.states),))
    ran, details = _reduction_note(red, inner)
    if space.home:
        return replace(inner, details=details, runs=(ran, *inner.runs))
    assert space.away is not None
    lifted = red.lift(space.away)
    _check_trace(net, lifted)
    return replace(inner, trace=lifted, details=dict(details, reachable=True, shortest=False),
                   runs=(ran, *inner.runs), shortest=False)
