"""Breadth-first reachability: the state space of a net, level by level, vectorised with numpy.

The search is level-synchronous: every marking of one BFS level is expanded at once (in
chunks of rows), so the work per level is a fixed number of array operations, not a Python
loop over states.  A marking is stored as a row of a numpy array:

* the *bitset* representation (ordinary nets whose initial marking is 1-safe) packs a marking
  into ``ceil(P / 64)`` ``uint64`` words, fires a transition as ``(m & ~pre) | post`` and
  flags ``(m & ~pre) & post != 0`` as a step out of the 1-safe world (a safety violation,
  never a silent merge of two tokens);
* the *packed* representation (any other P/T net: weights, read arcs, counts above one)
  keeps each place's count in a bit field with a guard bit above it, so that enabling is
  one subtraction per word and firing one addition (``_Packed``).  The fields are sized
  from structural bounds (:mod:`petriflow.check._bounds`) when a place invariant proves
  them; otherwise they are guessed and a count that reaches its guard bit restarts the
  search with that field doubled;
* the *count* representation keeps an ``int64`` count per place and fires with the
  incidence matrix: where a field would need more than 62 bits.

A block of one-word bitset rows (or a small block of wider ones) is expanded through a
``rows x transitions`` table of enabling tests.  A large block of multi-word rows is expanded
transition by transition instead, each testing only the words its pre-set and read arcs
touch: a compiled dataflow net (three or four words, a handful of transitions enabled per
marking, each touching a few neighbouring places) would otherwise spend most of its time on
words and pairs that cannot matter.

Each level is kept sorted by key, which gives deduplication (sort, drop equal neighbours),
membership of successors in the visited set (``searchsorted`` against a few sorted runs that
are merged as they grow, so the cost stays ``O(N log N)`` however many levels there are) and
state numbering (level offset plus rank) for free.  On the bitset path a level's successor
keys are deduplicated and looked up once per level (or whenever ``_PENDING_KEYS`` of them
wait), not once per chunk: the chunks of a level share most successors, and a dense batch
of sorted queries finds the visited runs in cache.  A bitset of up to 64 places is its own
key; wider rows are keyed by a 64-bit hash (sorted as one ``uint64``, which numpy does fast)
with the row beside it, and every pair of equal hashes is checked row against row, so a
collision is never a merge: it restarts the search on the rows' bytes as keys.  States are
numbered in BFS order, so the first witness found is at the smallest depth and its trace is
a shortest one.

Traces are rebuilt backwards.  On the bitset path the predecessor of ``s`` through ``t`` is
unique, ``(s & ~post) | pre``, and is looked up in the previous level, so no parent pointers
are stored.  On the count path a parent index and a transition are kept per state, because
unboundedness is detected on the BFS tree: a new marking that strictly covers one of its
ancestors proves the net unbounded (the pumping argument of Karp and Miller, 1969, "Parallel
program schemata").  A new state is compared with its parent and with its ancestors on the
levels ``0, k, 2k, ...`` (``k = _COVER_STRIDE``, reached through one stored pointer per state
of those levels), not with every ancestor, which would cost the depth per state.  The test
still always fires on an unbounded net: by König's lemma its BFS tree has an infinite path,
and by Dickson's lemma the path's states on levels ``0, k, 2k, ...`` contain a pair
``m_ik <= m_jk`` (strict, as the states of a path are distinct), which the test of level
``jk`` finds.  A net with a positive place sub-invariant is bounded and needs no such test
(see ``_Packed``).

The representations and their keys are in :mod:`petriflow.check._markings`, the budgets and
the memory measurement in :mod:`petriflow.check._budget`; this module is the search over them.
Budgets (``max_states``, ``timeout``, ``max_memory``) are checked after every chunk; one that
runs out ends the search with the numbers reached, never with a guess.  The memory a search
holds is what the process's resident size grew by since it started (``/proc/self/statm``),
or the sizes of the arrays it holds where those say more (the resident size lags behind a
chunk's temporaries); ``peak_bytes`` is the largest such figure.  The arrays alone undercount
the process 2-2.5x (allocator slack, temporaries, the visited runs' merge copies).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from petriflow.check._bounds import UNBOUNDED
from petriflow.check._budget import Budget, _Progress, resident_bytes
from petriflow.check._markings import (
    Collision,
    Overflow,
    _Bits,
    _Counts,
    _KeySet,
    _Packed,
    _Rep,
    fast_path_applies,
    refuse_beyond_int64,
)
from petriflow.nets import Marking, Net

__all__ = ["ReachabilityGraph", "StateSpace", "explore", "reachability_graph"]

Array = npt.NDArray[Any]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

#: Successor pairs generated per chunk: large enough to amortise numpy's per-call cost,
#: small enough that the temporaries of one chunk stay in the tens of megabytes.
_CHUNK_PAIRS = 1 << 19
#: Bitset successor keys of one level held before they are deduplicated and looked up in
#: the visited set: one lookup per level is cheapest, this bounds the memory of a wide one.
_PENDING_KEYS = 1 << 22
#: The covering test compares a new state with its parent and with its ancestors on every
#: this-many-th level only: that keeps it complete (see the module's docstring) at a
#: fraction of the cost of walking every ancestor.
_COVER_STRIDE = 8
#: Arrays' growth in bytes, or seconds, after which the resident size is read again.
_READ_GROWN = 4 << 20
_READ_EVERY = 0.005
#: Bits first given to a place's count when no invariant bounds the net (it doubles on
#: overflow), and the widest field before the search falls back to int64 counts.
_GUESS_BITS = 6
_MAX_FIELD_BITS = 62


# -- the search ------------------------------------------------------------------------


class LeftSafeWorld(Exception):
    """Internal: the bitset search met an unsafe step and the caller wants the full space."""


@dataclass(slots=True)
class Hit:
    """Where a search stopped on a witness: the state (level, rank) and what it showed."""

    kind: str
    level: int
    index: int
    transition: int | None = None
    ancestor: tuple[int, int] | None = None


#: A check on new states: gets the level number and the token counts of its states (rows in
#: rank order) and returns the rank of a violating state or ``None``.
StateCheck = Callable[[int, IntArray], int | None]
#: Which dead states (token counts) are terminal, i.e. not deadlocks.
TerminalMask = Callable[[IntArray], BoolArray]


class Search:
    """One breadth-first search of one net; run it once, then read its numbers and traces.

    The options say what stops it early: a non-terminal dead state (``deadlock``), an
    unsafe step on the bitset path (``unsafe``: ``"stop"`` reports it, ``"raise"`` raises
    :class:`LeftSafeWorld`; the count path has no such step), a new state failing
    ``check``, a covered ancestor (``cover``), or every transition having fired
    (``until_all_fired``).
    """

    def __init__(
        self,
        net: Net,
        budget: Budget,
        *,
        bits: bool,
        hashed: bool = True,
        progress: bool | None = None,
        deadlock: TerminalMask | None = None,
        unsafe: str = "raise",
        check: StateCheck | None = None,
        cover: bool = False,
        until_all_fired: bool = False,
        start: float | None = None,
        bounds: Sequence[int] | None = None,
        widths: Sequence[int] | None = None,
        tick: Callable[[int], None] | None = None,
    ) -> None:
        self.net = net
        #: Called with the states stored so far after every chunk: a portfolio runs its
        #: other methods there, and stops this search by raising.
        self.tick = tick
        self.budget = budget
        self.rep: _Rep
        if bits:
            self.rep = _Bits(net, hashed)
        elif bounds is not None and _Packed.fits(net, bounds):
            self.rep = _Packed(net, bounds, hashed)
        elif bounds is None and widths is not None:
            self.rep = _Packed(net, [(1 << b) - 1 for b in widths], hashed, proven=False)
        else:
            self.rep = _Counts(net, hashed)
        self.deadlock = deadlock
        self.unsafe = unsafe
        self.check = check
        # A structurally bounded net covers no ancestor: the test could only cost time.
        self.cover = cover and bounds is None and not bits
        # Parent pointers: on the count path, and wherever the covering test walks the tree.
        self.tree = self.rep.kind == "counts" or self.cover
        self.until_all_fired = until_all_fired
        self.start = time.monotonic() if start is None else start
        self.progress = _Progress(progress, self.start)
        self.levels: list[Array] = []
        self.offsets: list[int] = [0]
        self.parents: list[IntArray] = []
        self.via: list[IntArray] = []
        #: Per level ``j * _COVER_STRIDE``, each state's ancestor ``_COVER_STRIDE`` levels up.
        self.skips: dict[int, IntArray] = {}
        self.visited = _KeySet(self.rep.keying)
        self.states = 0
        self.edges = 0
        self.deadlocks = 0
        self.fired = np.zeros(len(net.transitions), dtype=np.bool_)
        self.max_tokens = 0
        self.safe = True
        self.complete = False
        self.reason: str | None = None
        self.hit: Hit | None = None
        self.peak_bytes = 0
        self.resident_at_start = resident_bytes()
        #: The resident growth last read, and the arrays' bytes and the time it was read at.
        self._grown = 0
        self._held_when_read = 0
        self._read_at = self.start
        self.seconds = 0.0

    # -- bookkeeping -------------------------------------------------------------------

    def _held(self) -> int:
        held = self.visited.nbytes + sum(a.nbytes for a in self.levels)
        held += sum(a.nbytes for a in self.skips.values())
        return held + sum(a.nbytes for a in self.parents) + sum(a.nbytes for a in self.via)

    def _memory(self, extra: int = 0, read: bool = False) -> int:
        """Bytes this search holds: resident growth, or its arrays where those say more.

        The resident size is read once the arrays grew by ``_READ_GROWN`` bytes or
        ``_READ_EVERY`` seconds passed since it was last read (or when ``read``); in
        between, the growth last read plus the arrays' growth since (a read costs as much
        as a small level's expansion)."""
        held = self._held() + extra
        now = time.monotonic()
        if read or held - self._held_when_read >= _READ_GROWN \
                or now - self._read_at >= _READ_EVERY:
            self._grown = resident_bytes() - self.resident_at_start
            self._held_when_read, self._read_at = held, now
        return max(self._grown + max(0, held - self._held_when_read), held)

    def _over_budget(self, extra: int) -> str | None:
        held = self._memory(extra)
        self.peak_bytes = max(self.peak_bytes, held)
        b = self.budget
        if b.max_memory is not None and held > b.max_memory:
            return (f"max_memory={b.max_memory} bytes reached (about {held} bytes of memory "
                    f"held)")
        took = time.monotonic() - self.start
        if b.timeout is not None and took > b.timeout:
            return f"timeout={b.timeout:g} s reached"
        if (b.settle_timeout is not None and self.states > b.settle_states
                and took > b.settle_timeout):
            return f"timeout={b.settle_timeout:g} s reached past {b.settle_states} states"
        return None

    def _stop(self, reason: str) -> None:
        self.reason = (f"{reason} after {self.states} states, {self.edges} edges, "
                       f"{len(self.levels)} levels")

    def _add_level(self, keys: Array, parents: IntArray | None, via: IntArray | None) -> None:
        self.levels.append(keys)
        self.offsets.append(self.offsets[-1] + len(keys))
        self.visited.add(keys)
        self.states += len(keys)
        if parents is not None and via is not None:
            self.parents.append(parents)
            self.via.append(via)
        rows = self.rep.rows(keys)
        if isinstance(self.rep, _Packed):
            self.max_tokens = max(self.max_tokens, self.rep.max_tokens(rows))
        elif self.rep.kind == "counts":
            self.max_tokens = max(self.max_tokens, int(rows.max(initial=0)))
        elif np.any(rows != 0):
            self.max_tokens = max(self.max_tokens, 1)

    def _check_new(self, level: int) -> bool:
        if self.check is None:
            return False
        keys = self.levels[level]
        for lo in range(0, len(keys), _CHUNK_PAIRS // 8):
            counts = self.rep.counts(self.rep.rows(keys[lo: lo + _CHUNK_PAIRS // 8]))
            found = self.check(level, counts)
            if found is not None:
                self.hit = Hit("state", level, lo + found)
                return True
        return False

    def _covering(self, level: int) -> bool:
        """Whether a state of ``level`` strictly covers its parent or an ancestor on a
        level that is a multiple of ``_COVER_STRIDE``."""
        rows = self.rep.rows(self.levels[level])
        k = _COVER_STRIDE
        anc = self.parents[level - 1]
        d = level - 1
        if self._covers(rows, level, d, anc):
            return True
        sampled = (d // k) * k
        while d > sampled:
            anc = self.parents[d - 1][anc]
            d -= 1
        if level % k == 0:
            self.skips[level] = anc
        while True:
            if d != level - 1 and self._covers(rows, level, d, anc):
                return True
            if d == 0:
                return False
            anc = self.skips[d][anc]
            d -= k

    def _covers(self, rows: Array, level: int, d: int, anc: IntArray) -> bool:
        arows = np.take(self.rep.rows(self.levels[d]), anc, axis=0)
        # Distinct states: covering is strict wherever it holds.
        if isinstance(self.rep, _Packed):
            covers = self.rep.covers(rows, arows)
        else:
            covers = np.asarray((rows >= arows).all(axis=1), dtype=np.bool_)
        if not covers.any():
            return False
        i = int(np.flatnonzero(covers)[0])
        self.hit = Hit("cover", level, i, ancestor=(d, int(anc[i])))
        return True

    # -- the level loop ----------------------------------------------------------------

    def run(self) -> Search:
        """Explore until the space is complete, a witness is found, or a budget runs out."""
        rep = self.rep
        self._add_level(rep.initial(self.net), None, None)
        if self._check_new(0):
            return self._finish()
        n_t = max(1, len(self.net.transitions))
        rows_per_chunk = max(1, _CHUNK_PAIRS // n_t)
        while True:
            level = len(self.levels) - 1
            frontier = self.levels[level]
            if self.budget.max_depth is not None and level >= self.budget.max_depth:
                self._stop(f"max_depth={self.budget.max_depth} reached")
                return self._finish()
            parts: list[Array] = []
            part_parents: list[IntArray] = []
            part_via: list[IntArray] = []
            pending = pending_keys = 0
            for lo in range(0, len(frontier), rows_per_chunk):
                rows = rep.rows(frontier[lo: lo + rows_per_chunk])
                # Only the count path needs the pairs in order (parents); the first
                # clash is picked by (source, transition) below.
                exp = rep.expand(rows, ordered=self.tree)
                self.edges += len(exp.transition)
                self.fired |= exp.fired
                dead = exp.dead
                n_dead = int(dead.sum())
                self.deadlocks += n_dead
                if n_dead and self.deadlock is not None and self._dead_hit(level, lo, rows, dead):
                    return self._finish()
                if exp.clash is not None and exp.clash.any():
                    self.safe = False
                    if self.unsafe == "raise":
                        raise LeftSafeWorld
                    if self.unsafe == "stop":
                        at = np.flatnonzero(exp.clash)
                        j = int(at[np.lexsort((exp.transition[at], exp.source[at]))[0]])
                        self.hit = Hit("unsafe", level, lo + int(exp.source[j]),
                                       int(exp.transition[j]))
                        return self._finish()
                if self.until_all_fired and self.fired.all():
                    self.complete = False
                    return self._finish()
                keys = rep.keys(exp.successors)
                if self.tree:
                    order = rep.keying.order(keys)
                    skeys = np.take(keys, order, axis=0)
                    first = rep.keying.firsts(skeys)
                    skeys, order = skeys[first], order[first]
                    fresh = self.visited.fresh(skeys)
                    parts.append(skeys[fresh])
                    part_parents.append(lo + exp.source[order[fresh]])
                    part_via.append(exp.transition[order[fresh]])
                else:
                    # Duplicates go and the visited set is consulted once per level
                    # (below): one lookup of a level's distinct successors costs far less
                    # than one per chunk, as the chunks share most successors and denser
                    # queries hit the cache.
                    parts.append(keys)
                    pending_keys += len(keys)
                    if pending_keys > _PENDING_KEYS:
                        parts = [self.visited.missing(rep.keying.unique(np.concatenate(parts)))]
                        pending_keys = len(parts[0])
                        pending = 0
                pending += parts[-1].nbytes
                scratch = exp.source.nbytes * 3 + exp.successors.nbytes * 4
                reason = self._over_budget(pending + scratch)
                if reason is not None:
                    self._stop(reason)
                    return self._finish()
                if self.tick is not None:
                    self.tick(self.states)
                self.progress.update(self.states, len(frontier), level)
            merged = np.concatenate(parts)
            if self.tree:
                parents_all = np.concatenate(part_parents)
                via_all = np.concatenate(part_via)
                order = rep.keying.order(merged)
                smerged = np.take(merged, order, axis=0)
                first = rep.keying.firsts(smerged)
                new = smerged[first]
                new_parents: IntArray | None = parents_all[order[first]]
                new_via: IntArray | None = via_all[order[first]]
            else:
                new = self.visited.missing(rep.keying.unique(merged))
                new_parents = new_via = None
            del merged, parts
            if len(new) == 0:
                self.complete = True
                return self._finish()
            limit = self.budget.max_states
            if limit is not None and self.states + len(new) > limit:
                keep = limit - self.states
                new = new[:keep]
                if new_parents is not None and new_via is not None:
                    new_parents, new_via = new_parents[:keep], new_via[:keep]
                self._add_level(new, new_parents, new_via)
                self._stop(f"max_states={limit} reached")
                self._check_new(level + 1)
                return self._finish()
            self._add_level(new, new_parents, new_via)
            if self._check_new(level + 1):
                return self._finish()
            if self.cover and self._covering(level + 1):
                self._stop(UNBOUNDED)
                return self._finish()

    def _dead_hit(self, level: int, lo: int, rows: Array, dead: Array) -> bool:
        if self.deadlock is None:
            raise AssertionError("no terminal predicate to judge dead states by")
        idx = np.flatnonzero(dead)
        terminal = self.deadlock(self.rep.counts(rows[idx]))
        real = idx[~terminal]
        if len(real) == 0:
            return False
        self.hit = Hit("deadlock", level, lo + int(real[0]))
        return True

    def _finish(self) -> Search:
        self.seconds = time.monotonic() - self.start
        self.peak_bytes = max(self.peak_bytes, self._memory(read=True))
        frontier = len(self.levels[-1]) if self.levels else 0
        self.progress.update(self.states, frontier, len(self.levels) - 1, final=True)
        return self

    # -- reading the answer ------------------------------------------------------------

    def key(self, level: int, index: int) -> Array:
        return self.levels[level][index: index + 1]

    def marking(self, level: int, index: int) -> Marking:
        counts = self.rep.counts(self.rep.rows(self.key(level, index)))[0]
        return Marking(int(n) for n in counts[: len(self.net.places)])

    def trace(self, level: int, index: int) -> list[int]:
        """A shortest firing sequence from the initial marking to state ``(level, index)``."""
        steps: list[int] = []
        if self.tree:
            for d in range(level, 0, -1):
                steps.append(int(self.via[d - 1][index]))
                index = int(self.parents[d - 1][index])
            steps.reverse()
            return steps
        row = self.rep.rows(self.key(level, index))
        for d in range(level, 0, -1):
            _, transition, cand = self.rep.predecessors(row)
            inside = self.rep.keying.locate(self.levels[d - 1], self.rep.keys(cand))[1]
            if not inside.any():
                raise AssertionError(f"state at level {d} has no predecessor at level {d - 1}")
            j = int(np.flatnonzero(inside)[0])
            steps.append(int(transition[j]))
            row = cand[j: j + 1]
        steps.reverse()
        return steps

    def global_index(self) -> tuple[Array, IntArray]:
        """Every stored key sorted, with the BFS number of each (for lookups by key)."""
        keys = np.concatenate(self.levels)
        order = self.rep.keying.order(keys)
        return np.take(keys, order, axis=0), order

    def key_of(self, marking: Sequence[int]) -> Array | None:
        """The key of ``marking`` in this search's representation (``None`` if it has none)."""
        if self.rep.kind == "bits" and any(n > 1 for n in marking):
            return None
        if isinstance(self.rep, _Packed) and any(
                n >= 1 << b for n, b in zip(marking, self.rep.field_bits, strict=True)):
            return None
        return self.rep.initial(self.net.with_initial(marking))

    def level_of(self, state: int) -> tuple[int, int]:
        level = int(np.searchsorted(np.asarray(self.offsets), state, side="right")) - 1
        return level, state - self.offsets[level]


def lookup(s: Search, sorted_keys: Array, numbers: IntArray, queries: Array) -> IntArray:
    """The BFS numbers of ``queries`` (``-1`` where a query is not a stored state of ``s``)."""
    at, found = s.rep.keying.locate(sorted_keys, queries)
    return np.where(found, numbers[at] if len(numbers) else -1, -1)


def search(
    net: Net,
    budget: Budget,
    *,
    progress: bool | None = None,
    deadlock: TerminalMask | None = None,
    stop_unsafe: bool = False,
    check: StateCheck | None = None,
    cover: bool = False,
    until_all_fired: bool = False,
    counts: bool = False,
    tick: Callable[[int], None] | None = None,
) -> Search:
    """Run a search on the fastest representation that is exact for ``net``.

    The bitset path starts when it applies (and ``counts`` does not ask for token counts
    from the start); if it meets an unsafe step and the caller did not ask to stop there
    (``stop_unsafe``), the search restarts on the count path.  There, a structurally
    bounded net (:func:`~petriflow.check._bounds.structural_bounds`) packs its counts into
    bit fields and skips the covering test; any other keeps one int64 per place and tests
    covering.  Hashed keys are tried first and byte keys after a hash collision.  Restarts
    count the time already spent against the timeout.  ``tick`` is called after every
    chunk of work (see :class:`Search`).
    """
    start = time.monotonic()

    def run(bits: bool, hashed: bool, bounds: Sequence[int] | None,
            widths: Sequence[int] | None) -> Search:
        return Search(net, budget, bits=bits, hashed=hashed, progress=progress,
                      deadlock=deadlock, unsafe="stop" if stop_unsafe else "raise",
                      check=check, cover=cover, until_all_fired=until_all_fired,
                      start=start, bounds=bounds, widths=widths, tick=tick).run()

    def keyed(bits: bool, bounds: Sequence[int] | None = None,
              widths: Sequence[int] | None = None) -> Search:
        try:
            return run(bits, True, bounds, widths)
        except Collision:
            return run(bits, False, bounds, widths)

    if fast_path_applies(net) and not counts:
        try:
            return keyed(True)
        except LeftSafeWorld:
            pass
    from petriflow.check._bounds import structural_bounds

    refuse_beyond_int64(net)  # before the incidence matrix that the bounds are read from
    bounds = structural_bounds(net)
    if bounds is not None:
        return keyed(False, bounds=bounds)
    # No invariant bounds the net: guess fields a few bits wider than what the initial
    # marking and the weights need, and double a place's field each time it overflows.
    top = [0] * len(net.places)
    for table in (net.pre, net.post, net.read):
        for arcs in table:
            for p, w in arcs:
                top[p] = max(top[p], w)
    widths = [max(_GUESS_BITS, max(m, w).bit_length() + 2)
              for m, w in zip(net.initial, top, strict=True)]
    while all(b <= _MAX_FIELD_BITS for b in widths):
        try:
            return keyed(False, widths=widths)
        except Overflow as grown:
            for p in grown.places:
                widths[p] *= 2
    return keyed(False)


# -- public values ---------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class StateSpace:
    """The size of a net's reachable state space and how the exploration went.

    ``complete`` is true when every reachable marking was expanded; otherwise ``reason``
    says which budget ran out (or ``"unbounded"``) and the numbers are those reached.
    ``safe`` and ``bounded`` are ``None`` when the part explored does not decide them.
    ``edges`` counts firings ``(marking, transition)``; ``deadlocks`` counts reachable
    markings that enable nothing; ``levels`` is the number of BFS levels (depth + 1).
    """

    states: int
    edges: int
    complete: bool
    reason: str | None
    safe: bool | None
    bounded: bool | None
    max_tokens: int
    deadlocks: int
    seconds: float
    peak_bytes: int
    levels: int
    method: str = "bits"

    @property
    def states_per_second(self) -> float:
        """Markings stored per second of the run."""
        return self.states / self.seconds if self.seconds > 0 else float("inf")


def explore(
    net: Net,
    *,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    progress: bool | None = None,
) -> StateSpace:
    """Explore the reachable markings of ``net`` breadth-first and count them.

    Parameters
    ----------
    net : Net
        Any place/transition net (weights and read arcs included).
    max_states, timeout, max_memory : int, float, int, optional
        Budgets: markings stored, seconds, and bytes of memory the search may add to the
        process's resident size (default: half the memory available).  Past one the
        answer is incomplete, with the numbers reached.
    progress : bool, optional
        ``True`` always reports on stderr, ``False`` never, ``None`` (default) once the run
        has lasted about three seconds.

    Returns
    -------
    StateSpace
        The counts; an unbounded net ends incomplete with ``reason="unbounded"`` and
        ``bounded=False``.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
    ...                     initial={"a": 1})
    >>> space = explore(net)
    >>> space.states, space.edges, space.complete, space.safe, space.deadlocks
    (2, 2, True, True, 0)
    >>> grow = Net.from_arcs(pre={"t": ["p"]}, post={"t": {"p": 2}}, initial={"p": 1})
    >>> explore(grow).bounded
    False
    """
    budget = Budget.of(max_states, timeout, max_memory)
    s = search(net, budget, progress=progress, cover=True)
    return space_of(s)


def space_of(s: Search) -> StateSpace:
    """The :class:`StateSpace` summary of a finished search."""
    unbounded = s.hit is not None and s.hit.kind == "cover"
    if s.complete:
        safe: bool | None = s.safe and s.max_tokens <= 1
        bounded: bool | None = True
    else:
        safe = False if (not s.safe or s.max_tokens > 1 or unbounded) else None
        bounded = False if unbounded else None
    return StateSpace(
        states=s.states,
        edges=s.edges,
        complete=s.complete,
        reason=s.reason,
        safe=safe,
        bounded=bounded,
        max_tokens=s.max_tokens,
        deadlocks=s.deadlocks,
        seconds=s.seconds,
        peak_bytes=s.peak_bytes,
        levels=len(s.levels),
        method=s.rep.kind,
    )


@dataclass(frozen=True, slots=True, eq=False)
class ReachabilityGraph:
    """The reachable markings of a net and the firings between them.

    States are numbered in BFS order (``initial`` is 0, a state's number grows with its
    depth).  ``markings`` is a ``(states, places)`` array of token counts; the edges are
    three parallel arrays ``sources``, ``transitions``, ``targets`` (one entry per firing,
    sorted by source).  ``depth[i]`` is the length of a shortest firing sequence to state
    ``i``.  When ``complete`` is false a budget ran out (``space.reason``): the graph holds the
    states stored, and only the edges between them.
    """

    net: Net = field(repr=False)
    markings: npt.NDArray[np.integer]
    sources: IntArray
    transitions: IntArray
    targets: IntArray
    depth: IntArray
    space: StateSpace
    initial: int = 0
    _numbers: dict[bytes, int] | None = field(default=None, repr=False, compare=False)

    @property
    def complete(self) -> bool:
        """Whether every reachable marking and firing is in the graph."""
        return self.space.complete

    def __len__(self) -> int:
        return len(self.markings)

    @property
    def edges(self) -> IntArray:
        """The edges as one ``(firings, 3)`` array of ``(source, transition, target)`` rows."""
        return np.stack((self.sources, self.transitions, self.targets), axis=1)

    def marking(self, i: int) -> Marking:
        """The marking of state ``i``."""
        return Marking(int(n) for n in self.markings[i])

    def index(self, marking: Sequence[int]) -> int | None:
        """The number of the state with this marking, or ``None`` when it is not stored.

        The first call builds a hash table of the markings (one pass); later calls are
        constant time.
        """
        if self._numbers is None:
            rows = np.ascontiguousarray(self.markings)
            object.__setattr__(self, "_numbers", {r.tobytes(): i for i, r in enumerate(rows)})
        assert self._numbers is not None
        key = np.asarray(marking, dtype=self.markings.dtype)
        if key.shape != (self.markings.shape[1],) or not np.array_equal(key, marking):
            return None
        return self._numbers.get(key.tobytes())

    def successors(self, i: int) -> list[tuple[int, int]]:
        """``(transition, target)`` for each firing out of state ``i``."""
        lo, hi = np.searchsorted(self.sources, [i, i + 1])
        return [(int(t), int(d)) for t, d in
                zip(self.transitions[lo:hi], self.targets[lo:hi], strict=True)]

    def deadlocks(self) -> IntArray:
        """The numbers of the stored states that enable nothing (in a complete graph)."""
        out = np.ones(len(self.markings), dtype=np.bool_)
        out[self.sources] = False
        return np.flatnonzero(out).astype(np.int64)

    def to_networkx(self) -> object:
        """A ``networkx.MultiDiGraph``: nodes are state numbers (attribute ``marking``), edges
        carry the transition index (``transition``) and name (``label``)."""
        import networkx as nx

        g = nx.MultiDiGraph()
        for i in range(len(self.markings)):
            g.add_node(i, marking=self.marking(i))
        names = [t.name for t in self.net.transitions]
        for s, t, d in zip(self.sources.tolist(), self.transitions.tolist(),
                           self.targets.tolist(), strict=True):
            g.add_edge(s, d, transition=t, label=names[t])
        return g


def reachability_graph(
    net: Net,
    *,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    progress: bool | None = None,
) -> ReachabilityGraph:
    """The reachability graph of ``net``: markings, and ``(source, transition, target)`` edges.

    Budgets are those of :func:`explore`; the edge arrays are built in a second pass over
    the stored states and count against ``max_memory`` too.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
    ...                     initial={"a": 1})
    >>> g = reachability_graph(net)
    >>> len(g), g.marking(1), g.successors(0)
    (2, Marking((0, 1)), [(0, 1)])
    """
    budget = Budget.of(max_states, timeout, max_memory)
    s = search(net, budget, progress=progress, cover=True)
    return graph_of(s)


def graph_of(s: Search) -> ReachabilityGraph:
    """The reachability graph of a finished search (its stored states).

    When the edge arrays of every stored state would pass ``max_memory``, the graph keeps the
    shallowest levels whose edges fit (at least the initial state) and says so: it is
    incomplete, with the reason, like a graph whose search ran out of budget.
    """
    space = space_of(s)
    n_places = len(s.net.places)
    stored = sum(len(keys) for keys in s.levels)
    edges_bytes = space.edges * 24 + sum(k.nbytes for k in s.levels) * 2 + stored * n_places
    limit = s.budget.max_memory
    levels = list(s.levels)
    if limit is not None and edges_bytes + s.peak_bytes > limit:
        per_state = edges_bytes / max(1, stored)
        room = max(0.0, limit - s.peak_bytes) / per_state
        keep = 1
        while keep < len(levels) and s.offsets[keep] + len(levels[keep]) <= room:
            keep += 1
        levels = levels[:keep]
        space = replace(space, complete=False, reason=(
            f"max_memory={limit} bytes reached: the edges of all {stored} states need about "
            f"{edges_bytes + s.peak_bytes} bytes; the graph holds the states to depth "
            f"{keep - 1}"))
    all_keys = np.concatenate(levels)
    counts_dtype = np.uint8 if s.max_tokens < 256 else np.int64
    sorted_keys, numbers = s.global_index()
    kept = len(all_keys)
    markings = np.empty((kept, n_places), dtype=counts_dtype)
    depth = np.empty(kept, dtype=np.int64)
    sources: list[IntArray] = []
    transitions: list[IntArray] = []
    targets: list[IntArray] = []
    step = max(1, _CHUNK_PAIRS // max(1, len(s.net.transitions)))
    for level, keys in enumerate(levels):
        offset = s.offsets[level]
        depth[offset: offset + len(keys)] = level
        for lo in range(0, len(keys), step):
            rows = s.rep.rows(keys[lo: lo + step])
            markings[offset + lo: offset + lo + len(rows)] = s.rep.counts(rows)[:, :n_places]
            exp = s.rep.expand(rows)
            dst = lookup(s, sorted_keys, numbers, s.rep.keys(exp.successors))
            inside = (dst >= 0) & (dst < kept)
            sources.append(offset + lo + exp.source[inside])
            transitions.append(exp.transition[inside])
            targets.append(dst[inside])

    def cat(parts: list[IntArray]) -> IntArray:
        return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)

    return ReachabilityGraph(s.net, markings, cat(sources), cat(transitions), cat(targets),
                             depth, space)
