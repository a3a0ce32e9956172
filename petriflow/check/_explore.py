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

Budgets (``max_states``, ``timeout``, ``max_memory``) are checked after every chunk; one that
runs out ends the search with the numbers reached, never with a guess.  The memory a search
holds is what the process's resident size grew by since it started (``/proc/self/statm``),
or the sizes of the arrays it holds where those say more (the resident size lags behind a
chunk's temporaries); ``peak_bytes`` is the largest such figure.  The arrays alone undercount
the process 2-2.5x (allocator slack, temporaries, the visited runs' merge copies).
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, TextIO

import numpy as np
import numpy.typing as npt

from petriflow.check._bounds import UNBOUNDED
from petriflow.errors import CheckError
from petriflow.nets import Marking, Net

__all__ = ["ReachabilityGraph", "StateSpace", "explore", "reachability_graph"]

Array = npt.NDArray[Any]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

#: Successor pairs generated per chunk: large enough to amortise numpy's per-call cost,
#: small enough that the temporaries of one chunk stay in the tens of megabytes.
_CHUNK_PAIRS = 1 << 19
#: From this many rows on, a multi-word bitset block is expanded transition by transition:
#: below it the per-transition calls cost more than testing every word of every pair.
_SPARSE_ROWS = 512
#: Bitset successor keys of one level held before they are deduplicated and looked up in
#: the visited set: one lookup per level is cheapest, this bounds the memory of a wide one.
_PENDING_KEYS = 1 << 22
#: The largest token count of the count representation (its rows are ``int64``).
_MAX_COUNT = 2**63 - 1
#: The covering test compares a new state with its parent and with its ancestors on every
#: this-many-th level only: that keeps it complete (see the module's docstring) at a
#: fraction of the cost of walking every ancestor.
_COVER_STRIDE = 8
#: Bits first given to a place's count when no invariant bounds the net (it doubles on
#: overflow), and the widest field before the search falls back to int64 counts.
_GUESS_BITS = 6
_MAX_FIELD_BITS = 62
#: Progress appears on stderr once a run has lasted this long (``progress=None``).
_PROGRESS_AFTER = 3.0
_PROGRESS_EVERY = 2.0


#: The share of the memory available at the start that a search may add by default: the
#: rest covers what a level's merge holds for a moment between two budget checks (a copy
#: and a sort of the level's keys) and whatever else the machine runs meanwhile.
_DEFAULT_MEMORY_SHARE = 0.5


def _available_bytes() -> int:
    """The memory available now (``MemAvailable``, else physical memory, else 4 GiB)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError):
        return 4 << 30


def default_max_memory() -> int:
    """Half the memory available now: what a search may add to the process's resident size."""
    return int(_available_bytes() * _DEFAULT_MEMORY_SHARE)


try:
    _PAGE = os.sysconf("SC_PAGE_SIZE")
except (ValueError, OSError, AttributeError):
    _PAGE = 4096


def _statm_resident() -> int | None:
    try:
        with open("/proc/self/statm", "rb") as f:
            return int(f.read().split()[1]) * _PAGE
    except (OSError, IndexError, ValueError):
        return None


_HAS_STATM = _statm_resident() is not None


def resident_bytes() -> int:
    """The resident memory of this process now, in bytes.

    Read from ``/proc/self/statm``; where there is none, the peak resident size so far
    (``getrusage``), which never undercounts the present one.

    >>> resident_bytes() > 0
    True
    """
    if _HAS_STATM:
        now = _statm_resident()
        if now is not None:
            return now
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    # Linux and the BSDs give kilobytes, macOS bytes.
    return int(peak if sys.platform == "darwin" else peak * 1024)


# -- budgets and progress --------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Budget:
    """The limits of one search, validated once."""

    max_states: int | None = None
    timeout: float | None = None
    max_memory: int | None = None
    max_depth: int | None = None
    #: a probe's second timeout: once past ``settle_states`` states the search stops after
    #: ``settle_timeout`` seconds, so that a space that small is settled whatever the load
    #: of the machine (``timeout`` still bounds the whole search)
    settle_states: int = 0
    settle_timeout: float | None = None

    @classmethod
    def of(
        cls,
        max_states: int | None = None,
        timeout: float | None = None,
        max_memory: int | None = None,
        max_depth: int | None = None,
    ) -> Budget:
        for name, value in (("max_states", max_states), ("max_memory", max_memory),
                            ("max_depth", max_depth)):
            if value is not None and (not isinstance(value, int) or isinstance(value, bool)
                                      or value < 1):
                raise CheckError(f"{name}={value!r} is not a budget; give an int >= 1 or None")
        if timeout is not None and (isinstance(timeout, bool)
                                    or not isinstance(timeout, int | float)
                                    or not timeout > 0):
            raise CheckError(f"timeout={timeout!r} is not a budget; give seconds > 0 or None")
        memory = default_max_memory() if max_memory is None else max_memory
        return cls(max_states, None if timeout is None else float(timeout), memory, max_depth)


class _Progress:
    """Prints ``states, states/s, frontier`` on stderr when a run lasts (or when asked)."""

    def __init__(self, mode: bool | None, start: float, stream: TextIO | None = None) -> None:
        self.mode = mode
        self.start = start
        self.stream = stream
        self.last = start
        self.printed = False

    def update(self, states: int, frontier: int, level: int, *, final: bool = False) -> None:
        if self.mode is False:
            return
        now = time.monotonic()
        elapsed = now - self.start
        if self.mode is None and elapsed < _PROGRESS_AFTER:
            return
        if not final and now - self.last < _PROGRESS_EVERY and self.printed:
            return
        if final and not self.printed:
            return
        self.last = now
        self.printed = True
        rate = states / elapsed if elapsed > 0 else 0.0
        stream = self.stream if self.stream is not None else sys.stderr
        print(f"explore: {states:,} states, {rate:,.0f} states/s, frontier {frontier:,}, "
              f"level {level}, {elapsed:.1f} s{' (done)' if final else ''}", file=stream)


# -- keys: how markings are sorted, deduplicated and looked up ---------------------------


def sorted_unique(values: Array) -> Array:
    """The distinct entries of a flat array, sorted (numpy's ``unique`` is slower on big ones)."""
    s = np.sort(values)
    keep = np.ones(len(s), dtype=np.bool_)
    if len(s) > 1:
        keep[1:] = s[1:] != s[:-1]
    return s[keep]


class Collision(Exception):
    """Internal: two different markings share a 64-bit hash; the search restarts on byte keys."""


class _Keying:
    """Keys of markings: one entry per marking along axis 0, with a total order to sort by.

    ``locate`` finds queries in a sorted array of keys; ``firsts`` marks the first of each
    run of equal keys in a sorted array.
    """

    def keys(self, rows: Array) -> Array:
        raise NotImplementedError

    def rows(self, keys: Array) -> Array:
        raise NotImplementedError

    def order(self, keys: Array, stable: bool = False) -> IntArray:
        raise NotImplementedError

    def sort(self, keys: Array, stable: bool = False) -> Array:
        # ``take`` gathers whole rows several times faster than fancy indexing does.
        return np.take(keys, self.order(keys, stable), axis=0)

    def firsts(self, sorted_keys: Array) -> BoolArray:
        keep = np.ones(len(sorted_keys), dtype=np.bool_)
        if len(sorted_keys) > 1:
            keep[1:] = sorted_keys[1:] != sorted_keys[:-1]
        return keep

    def locate(
        self, run: Array, queries: Array, strict: bool = False
    ) -> tuple[IntArray, BoolArray]:
        """Positions of ``queries`` in the sorted ``run`` and whether each is there.

        ``strict`` (used when a query may be added to a set holding ``run``) raises
        :class:`Collision` where keys that must stay apart cannot be told apart.
        """
        if len(run) == 0:
            return np.zeros(len(queries), dtype=np.int64), np.zeros(len(queries), dtype=np.bool_)
        at = np.searchsorted(run, queries)
        np.minimum(at, len(run) - 1, out=at)
        found: BoolArray = run[at] == queries
        return at.astype(np.int64), found

    def unique(self, keys: Array) -> Array:
        s = self.sort(keys)
        return s[self.firsts(s)]


class _Flat(_Keying):
    """One uint64 word per marking: the word is the key (bitsets of up to 64 places)."""

    def keys(self, rows: Array) -> Array:
        return rows

    def rows(self, keys: Array) -> Array:
        return keys

    def order(self, keys: Array, stable: bool = False) -> IntArray:
        return np.argsort(keys, kind="stable" if stable else None).astype(np.int64)

    def sort(self, keys: Array, stable: bool = False) -> Array:
        return np.sort(keys, kind="stable" if stable else None)


class _Bytes(_Keying):
    """The row's bytes as one opaque value: exact, but numpy sorts such values slowly."""

    def __init__(self, dtype: type[np.generic], width: int) -> None:
        self.dtype = dtype
        self.width = width
        self.void = np.dtype((np.void, 8 * width))

    def keys(self, rows: Array) -> Array:
        return np.ascontiguousarray(rows, dtype=self.dtype).view(self.void).ravel()

    def rows(self, keys: Array) -> Array:
        return keys.view(self.dtype).reshape(-1, self.width)

    def order(self, keys: Array, stable: bool = False) -> IntArray:
        return np.argsort(keys, kind="stable" if stable else None).astype(np.int64)


_MIX = np.uint64(0x9E37_79B9_7F4A_7C15)
_FIN1 = np.uint64(0xFF51_AFD7_ED55_8CCD)
_FIN2 = np.uint64(0xC4CE_B9FE_1A85_EC53)


class _Hashed(_Keying):
    """A 64-bit hash in column 0, then the row's words: sorting and lookup go by the hash.

    Equal hashes of different rows are never merged: every comparison that finds two equal
    hashes also compares the rows.  A stored set holds one row per hash; a new marking whose
    hash a different stored (or sibling) marking has raises :class:`Collision`, upon which
    the search restarts with :class:`_Bytes` keys.
    """

    def __init__(self, dtype: type[np.generic], width: int) -> None:
        self.dtype = dtype
        self.width = width

    def keys(self, rows: Array) -> Array:
        words = np.ascontiguousarray(rows, dtype=self.dtype).view(np.uint64)
        words = words.reshape(len(rows), self.width)
        h = np.zeros(len(words), dtype=np.uint64)
        for i in range(self.width):
            h ^= words[:, i]
            h *= _MIX
            h ^= h >> np.uint64(29)
        h ^= h >> np.uint64(33)
        h *= _FIN1
        h ^= h >> np.uint64(33)
        h *= _FIN2
        h ^= h >> np.uint64(33)
        out = np.empty((len(words), 1 + self.width), dtype=np.uint64)
        out[:, 0] = h
        out[:, 1:] = words
        return out

    def rows(self, keys: Array) -> Array:
        return keys[:, 1:].view(self.dtype)

    def order(self, keys: Array, stable: bool = False) -> IntArray:
        return np.argsort(keys[:, 0], kind="stable" if stable else None).astype(np.int64)

    def firsts(self, sorted_keys: Array) -> BoolArray:
        keep = np.ones(len(sorted_keys), dtype=np.bool_)
        if len(sorted_keys) > 1:
            h = sorted_keys[:, 0]
            keep[1:] = h[1:] != h[:-1]
            differ = np.zeros(len(sorted_keys) - 1, dtype=np.bool_)
            for c in range(1, 1 + self.width):
                col = sorted_keys[:, c]
                differ |= col[1:] != col[:-1]
            if (differ & ~keep[1:]).any():
                raise Collision
        return keep

    def locate(
        self, run: Array, queries: Array, strict: bool = False
    ) -> tuple[IntArray, BoolArray]:
        at, found = super().locate(run[:, 0], queries[:, 0])
        hits = np.flatnonzero(found)
        same = (run[at[hits]] == queries[hits]).all(axis=1)
        if strict and not same.all():
            raise Collision
        found[hits[~same]] = False
        return at, found


class _KeySet:
    """A set of keys kept as sorted runs whose sizes at least halve from one to the next.

    Adding a level appends a run and merges neighbours of similar size, so a key takes part
    in ``O(log N)`` merges and a lookup visits ``O(log N)`` runs.
    """

    def __init__(self, keying: _Keying) -> None:
        self.keying = keying
        self.runs: list[Array] = []

    @property
    def nbytes(self) -> int:
        return sum(r.nbytes for r in self.runs)

    def add(self, sorted_keys: Array) -> None:
        self.runs.append(sorted_keys)
        while len(self.runs) > 1 and len(self.runs[-2]) <= 2 * len(self.runs[-1]):
            last = self.runs.pop()
            # Two sorted runs side by side: the stable sort (a timsort) merges them in
            # linear time, where the default one sorts them afresh.
            self.runs[-1] = self.keying.sort(np.concatenate((self.runs[-1], last)), stable=True)

    def fresh(self, sorted_keys: Array) -> BoolArray:
        """Which of ``sorted_keys`` are not in the set."""
        out = np.ones(len(sorted_keys), dtype=np.bool_)
        for run in self.runs:
            out &= ~self.keying.locate(run, sorted_keys, strict=True)[1]
        return out

    def missing(self, sorted_keys: Array) -> Array:
        """The keys of ``sorted_keys`` not in the set (order kept)."""
        for run in reversed(self.runs):
            if len(sorted_keys) == 0:
                break
            sorted_keys = sorted_keys[~self.keying.locate(run, sorted_keys, strict=True)[1]]
        return sorted_keys


# -- marking representations -----------------------------------------------------------


@dataclass(slots=True)
class _Expansion:
    """The successor pairs of a block of rows: which row, which transition, which marking.

    ``fired`` says per transition whether some row enables it, ``dead`` per row whether it
    enables nothing.  Pairs come sorted by source row, then transition, unless the
    representation says otherwise (``_Rep.expand(rows, ordered=False)``).
    """

    source: IntArray
    transition: IntArray
    successors: Array
    clash: BoolArray | None
    fired: BoolArray
    dead: BoolArray


class _Rep:
    """How markings are stored: rows (what firing works on) and their keys (``keying``)."""

    width: int
    kind: str
    keying: _Keying

    def keys(self, rows: Array) -> Array:
        return self.keying.keys(rows)

    def rows(self, keys: Array) -> Array:
        return self.keying.rows(keys)

    def initial(self, net: Net) -> Array:
        raise NotImplementedError

    def expand(self, rows: Array, ordered: bool = True) -> _Expansion:
        raise NotImplementedError

    def predecessors(self, rows: Array) -> tuple[IntArray, IntArray, Array]:
        """Per row, every ``(row index, transition, predecessor row)`` that fires into it."""
        raise NotImplementedError

    def counts(self, rows: Array) -> IntArray:
        raise NotImplementedError


class _Bits(_Rep):
    """Bitset rows of ``W`` uint64 words; for ``W == 1`` rows and keys are one flat array."""

    kind = "bits"

    def __init__(self, net: Net, hashed: bool = True) -> None:
        self.n_places = len(net.places)
        self.width = max(1, math.ceil(self.n_places / 64))

        def words(masks: Sequence[int]) -> npt.NDArray[np.uint64]:
            out = np.zeros((len(masks), self.width), dtype=np.uint64)
            for t, mask in enumerate(masks):
                for w in range(self.width):
                    out[t, w] = (mask >> (64 * w)) & 0xFFFF_FFFF_FFFF_FFFF
            return out

        self.need = words(net.need_bits)
        self.pre = words(net.pre_bits)
        self.post = words(net.post_bits)
        self.keep = ~self.pre
        self.unpost = ~self.post
        # Per transition, the words its enabling test has to look at: a compiled net's
        # transition touches a few neighbouring places, so mostly one word of ``W``.
        self.tests = [[(w, self.need[t, w]) for w in range(self.width) if self.need[t, w]]
                      for t in range(len(net.transitions))] if self.width > 1 else []
        if self.width == 1:
            self.need1 = self.need[:, 0].copy()
            self.keep1 = self.keep[:, 0].copy()
            self.post1 = self.post[:, 0].copy()
            self.pre1 = self.pre[:, 0].copy()
            self.unpost1 = self.unpost[:, 0].copy()
            self.keying: _Keying = _Flat()
        elif hashed:
            self.keying = _Hashed(np.uint64, self.width)
        else:
            self.keying = _Bytes(np.uint64, self.width)

    def initial(self, net: Net) -> Array:
        bits = sum(1 << i for i, n in enumerate(net.initial) if n)
        row = np.array([[(bits >> (64 * w)) & 0xFFFF_FFFF_FFFF_FFFF
                         for w in range(self.width)]], dtype=np.uint64)
        return self.keys(row[:, 0].copy() if self.width == 1 else row)

    def expand(self, rows: Array, ordered: bool = True) -> _Expansion:
        if self.width == 1:
            enabled = (rows[:, None] & self.need1) == self.need1
            source, transition = np.nonzero(enabled)
            kept = rows[source] & self.keep1[transition]
            post = self.post1[transition]
            clash = (kept & post) != 0
            return _Expansion(source.astype(np.int64), transition.astype(np.int64),
                              kept | post, clash, enabled.any(axis=0), ~enabled.any(axis=1))
        if len(rows) < _SPARSE_ROWS:
            return self._expand_table(rows)
        return self._expand_sparse(rows, ordered)

    def _expand_table(self, rows: Array) -> _Expansion:
        # Word by word: numpy reduces a short last axis far slower than it combines whole
        # 2-D arrays.
        enabled = (rows[:, 0, None] & self.need[:, 0]) == self.need[:, 0]
        for w in range(1, self.width):
            enabled &= (rows[:, w, None] & self.need[:, w]) == self.need[:, w]
        source, transition = np.nonzero(enabled)
        successors = np.empty((len(source), self.width), dtype=np.uint64)
        clash = np.zeros(len(source), dtype=np.bool_)
        for w in range(self.width):
            kept = rows[source, w] & self.keep[transition, w]
            post = self.post[transition, w]
            clash |= (kept & post) != 0
            successors[:, w] = kept | post
        return _Expansion(source.astype(np.int64), transition.astype(np.int64), successors,
                          clash, enabled.any(axis=0), ~enabled.any(axis=1))

    def _expand_sparse(self, rows: Array, ordered: bool) -> _Expansion:
        # Transition by transition, testing only the words its pre-set and read arcs touch:
        # the table of all words costs ``W`` times as much, and the pairs are few (a
        # compiled net enables a handful of its transitions).
        cols = [np.ascontiguousarray(rows[:, w]) for w in range(self.width)]
        every = np.arange(len(rows), dtype=np.int64)
        hits: list[IntArray] = []
        for test in self.tests:
            if not test:
                hits.append(every)
                continue
            w, need = test[0]
            ok = (cols[w] & need) == need
            for w, need in test[1:]:
                ok &= (cols[w] & need) == need
            hits.append(ok.nonzero()[0])
        per_transition = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
        source = np.concatenate(hits) if hits else every[:0]
        transition = np.repeat(np.arange(len(hits), dtype=np.int64), per_transition)
        if ordered:
            # A stable sort by source keeps each row's transitions ascending.
            by_source = np.argsort(source, kind="stable")
            source, transition = source[by_source], transition[by_source]
        successors: Array = np.take(rows, source, axis=0) & np.take(self.keep, transition, axis=0)
        post = np.take(self.post, transition, axis=0)
        successors_post = successors & post
        clash = np.zeros(len(source), dtype=np.bool_)
        # A 1-safe net never clashes: one reduction over all words says so in one pass.
        if len(source) and np.bitwise_or.reduce(successors_post, axis=None):
            for w in range(self.width):
                clash |= successors_post[:, w] != 0
        successors |= post
        dead = np.bincount(source, minlength=len(rows)) == 0
        return _Expansion(source, transition, successors, clash, per_transition > 0, dead)

    def predecessors(self, rows: Array) -> tuple[IntArray, IntArray, Array]:
        # Firing t from m gives s = (m & ~pre) | post with no clash, so the only
        # candidate is m = (s & ~post) | pre; firing it forward confirms it.
        if self.width == 1:
            has_post = (rows[:, None] & self.post1) == self.post1
            cand = (rows[:, None] & self.unpost1) | self.pre1
            ok = has_post & ((cand & self.need1) == self.need1)
            ok &= ((cand & self.keep1) & self.post1) == 0
            ok &= ((cand & self.keep1) | self.post1) == rows[:, None]
            source, transition = np.nonzero(ok)
            return source.astype(np.int64), transition.astype(np.int64), cand[ok]
        s = rows[:, None, :]
        has_post = ((s & self.post) == self.post).all(axis=2)
        cand = (s & self.unpost) | self.pre
        ok = has_post & ((cand & self.need) == self.need).all(axis=2)
        ok &= (((cand & self.keep) & self.post) == 0).all(axis=2)
        ok &= (((cand & self.keep) | self.post) == s).all(axis=2)
        source, transition = np.nonzero(ok)
        return source.astype(np.int64), transition.astype(np.int64), cand[ok]

    def counts(self, rows: Array) -> IntArray:
        wide = rows.reshape(len(rows), -1).astype("<u8")
        bits = np.unpackbits(wide.view(np.uint8), axis=1, bitorder="little")
        return bits[:, : self.n_places].astype(np.int64)


def refuse_beyond_int64(net: Net) -> None:
    """Raise :class:`CheckError` when a starting count or an arc weight of ``net`` is beyond
    what the explorer's int64 counts (and the incidence matrices) can hold."""
    for t, tables in enumerate(zip(net.pre, net.post, net.read, strict=True)):
        for p, w in (arc for arcs in tables for arc in arcs):
            if w > _MAX_COUNT:
                raise CheckError(f"the arc between place {net.places[p].name!r} and "
                                 f"transition {net.transitions[t].name!r} weighs {w}; the "
                                 f"explorer counts tokens up to {_MAX_COUNT} (2**63 - 1)")
    for place, n in zip(net.places, net.initial, strict=True):
        if n > _MAX_COUNT:
            raise CheckError(f"place {place.name!r} starts with {n} tokens; the explorer "
                             f"counts tokens up to {_MAX_COUNT} (2**63 - 1)")


class _Counts(_Rep):
    """Rows of one int64 count per place."""

    kind = "counts"

    def __init__(self, net: Net, hashed: bool = True) -> None:
        refuse_beyond_int64(net)
        self.places = tuple(p.name for p in net.places)
        self.width = max(1, len(net.places))
        self.need = np.asarray(net.need_matrix, dtype=np.int64).reshape(-1, self.width)
        self.delta = np.asarray(net.incidence.T, dtype=np.int64).reshape(-1, self.width)
        self.keying = (_Hashed if hashed else _Bytes)(np.int64, self.width)

    def initial(self, net: Net) -> Array:
        row = np.zeros((1, self.width), dtype=np.int64)
        row[0, : len(net.places)] = net.initial
        return self.keys(row)

    def expand(self, rows: Array, ordered: bool = True) -> _Expansion:
        enabled = np.asarray((rows[:, None, :] >= self.need).all(axis=2), dtype=np.bool_)
        source, transition = np.nonzero(enabled)
        successors = np.take(rows, source, axis=0) + np.take(self.delta, transition, axis=0)
        # a firing only takes what is there, so a negative count is a sum that wrapped
        if successors.size and int(successors.min()) < 0:
            p = int(np.argwhere(successors < 0)[0][1])
            raise CheckError(f"place {self.places[p]!r} would hold more than {_MAX_COUNT} "
                             f"tokens (2**63 - 1), the most the explorer counts; the search "
                             f"cannot go on")
        fired = np.asarray(enabled.any(axis=0), dtype=np.bool_)
        dead = np.asarray(~enabled.any(axis=1), dtype=np.bool_)
        return _Expansion(source.astype(np.int64), transition.astype(np.int64),
                          successors, None, fired, dead)

    def predecessors(self, rows: Array) -> tuple[IntArray, IntArray, Array]:
        cand = rows[:, None, :] - self.delta
        ok = (cand >= self.need).all(axis=2)
        source, transition = np.nonzero(ok)
        return source.astype(np.int64), transition.astype(np.int64), cand[ok]

    def counts(self, rows: Array) -> IntArray:
        return np.asarray(rows, dtype=np.int64)


class _Packed(_Rep):
    """Token counts packed into bit fields of ``W`` uint64 words (structurally bounded nets).

    Place ``p`` gets a field of ``b_p`` bits, enough for its structural bound and for every
    weight on it, plus a guard bit above; fields never straddle a word.  With every count
    below ``2**b_p`` a whole word is tested at once: setting the guard bits and subtracting
    the packed needs of a transition leaves a field's guard bit set exactly where the place
    holds enough tokens (no field borrows from the next, as each need is below its guard).
    Firing adds the packed ``post - pre`` modulo ``2**64``: the true successor's fields are
    within their bounds, so no field carries into another.  A one-word marking is its own
    key, as on the bitset path.
    """

    kind = "packed"

    def __init__(self, net: Net, bounds: Sequence[int], hashed: bool = True,
                 proven: bool = True) -> None:
        # ``proven``: the bounds are structural, so no successor can outgrow its field.
        # Otherwise they are a guess, and every successor is checked: one whose count
        # reaches a guard bit raises :class:`Overflow` naming the places to widen.
        self.proven = proven
        n_places = len(net.places)
        need = np.asarray(net.need_matrix, dtype=np.int64).reshape(-1, n_places)
        pre = np.asarray(net.pre_matrix, dtype=np.int64).reshape(-1, n_places)
        post = np.asarray(net.post_matrix, dtype=np.int64).reshape(-1, n_places)
        top = np.maximum(need.max(axis=0, initial=0), post.max(axis=0, initial=0))
        self.n_places = n_places
        self.field_bits = [max(1, int(bound).bit_length(), int(top[p]).bit_length())
                           for p, bound in enumerate(bounds)]
        self.word: list[int] = []
        self.shift: list[int] = []
        word, used = 0, 0
        for bits in self.field_bits:
            if used + bits + 1 > 64:
                word, used = word + 1, 0
            self.word.append(word)
            self.shift.append(used)
            used += bits + 1
        self.width = word + 1 if n_places else 1
        self.guard = self._pack_rows(np.asarray(
            [[1 << b for b in self.field_bits]], dtype=object))[0]
        self.need = self._pack_rows(need)
        # Wraps modulo 2**64 on purpose: adding it to a marking that enables the transition
        # gives the successor exactly.
        self.delta = self._pack_rows(post) - self._pack_rows(pre)
        self.post_packed = self._pack_rows(post)
        if self.width == 1:
            self.guard1 = self.guard[0]
            self.need1 = self.need[:, 0].copy()
            self.delta1 = self.delta[:, 0].copy()
            self.keying: _Keying = _Flat()
        else:
            self.keying = (_Hashed if hashed else _Bytes)(np.uint64, self.width)

    @staticmethod
    def fits(net: Net, bounds: Sequence[int]) -> bool:
        """Whether every field (bound, weights and guard bit) fits in one word."""
        top = max((w for table in (net.pre, net.post, net.read) for arcs in table
                   for _, w in arcs), default=1)
        return all(max(b, top).bit_length() + 1 <= 64 for b in bounds)

    def _pack_rows(self, table: Array) -> npt.NDArray[np.uint64]:
        """Rows of per-place values (ints below their field's guard) packed into words."""
        out = np.zeros((len(table), self.width), dtype=np.uint64)
        for p in range(self.n_places):
            col = np.asarray(table[:, p], dtype=np.uint64) << np.uint64(self.shift[p])
            out[:, self.word[p]] |= col
        return out

    def initial(self, net: Net) -> Array:
        counts = np.asarray([list(net.initial)], dtype=np.int64).reshape(1, self.n_places)
        row = self._pack_rows(counts)
        return self.keys(row[:, 0].copy() if self.width == 1 else row)

    def _enabled(self, rows: Array, need: Array) -> BoolArray:
        if self.width == 1:
            g = self.guard1
            return np.asarray((((rows | g)[:, None] - need) & g) == g, dtype=np.bool_)
        enabled = np.ones((len(rows), len(need)), dtype=np.bool_)
        for w in range(self.width):
            g = self.guard[w]
            enabled &= (((rows[:, w] | g)[:, None] - need[:, w]) & g) == g
        return enabled

    def expand(self, rows: Array, ordered: bool = True) -> _Expansion:
        if self.width == 1:
            enabled = self._enabled(rows, self.need1)
            source, transition = np.nonzero(enabled)
            successors = rows[source] + self.delta1[transition]
        else:
            enabled = self._enabled(rows, self.need)
            source, transition = np.nonzero(enabled)
            successors = np.take(rows, source, axis=0) + np.take(self.delta, transition, axis=0)
        if not self.proven:
            self._check_fields(successors)
        fired = np.asarray(enabled.any(axis=0), dtype=np.bool_)
        dead = np.asarray(~enabled.any(axis=1), dtype=np.bool_)
        return _Expansion(source.astype(np.int64), transition.astype(np.int64), successors,
                          None, fired, dead)

    def _check_fields(self, successors: Array) -> None:
        # A count below twice its field's capacity stops at the guard bit (each weight is
        # below the capacity), so a set guard bit is exactly a count that does not fit.
        wide = successors.reshape(len(successors), self.width)
        over = [w for w in range(self.width) if np.bitwise_or.reduce(
            wide[:, w] & self.guard[w], initial=np.uint64(0))]
        if not over:
            return
        grown = []
        for p in range(self.n_places):
            if self.word[p] in over:
                bit = np.uint64(1 << (self.shift[p] + self.field_bits[p]))
                if np.bitwise_or.reduce(wide[:, self.word[p]] & bit, initial=np.uint64(0)):
                    grown.append(p)
        raise Overflow(grown)

    def covers(self, rows: Array, others: Array) -> BoolArray:
        """Per row, whether it holds at least the tokens of the same row of ``others``."""
        wide = rows.reshape(len(rows), self.width)
        low = others.reshape(len(others), self.width)
        out = np.ones(len(rows), dtype=np.bool_)
        for w in range(self.width):
            g = self.guard[w]
            out &= (((wide[:, w] | g) - low[:, w]) & g) == g
        return out

    def predecessors(self, rows: Array) -> tuple[IntArray, IntArray, Array]:
        # ``s = m + delta`` gives the candidate ``m = s - delta``; it is one exactly when it
        # enables the transition (then firing it gives ``s`` back).  A candidate whose
        # fields wrapped is no stored state, and the caller looks candidates up in the
        # previous level.
        wide = rows.reshape(len(rows), self.width)
        cand = wide[:, None, :] - self.delta[None, :, :]
        ok = np.ones(cand.shape[:2], dtype=np.bool_)
        for w in range(self.width):
            g = self.guard[w]
            ok &= (((wide[:, w, None] | g) - self.post_packed[:, w]) & g) == g
            ok &= (((cand[:, :, w] | g) - self.need[:, w]) & g) == g
        source, transition = np.nonzero(ok)
        found = cand[source, transition]
        return (source.astype(np.int64), transition.astype(np.int64),
                found[:, 0].copy() if self.width == 1 else found)

    def counts(self, rows: Array) -> IntArray:
        wide = rows.reshape(len(rows), self.width)
        out = np.empty((len(rows), self.n_places), dtype=np.int64)
        for p in range(self.n_places):
            mask = np.uint64((1 << self.field_bits[p]) - 1)
            out[:, p] = (wide[:, self.word[p]] >> np.uint64(self.shift[p])) & mask
        return out

    def max_tokens(self, rows: Array) -> int:
        wide = rows.reshape(len(rows), self.width)
        best = 0
        for p in range(self.n_places):
            mask = np.uint64((1 << self.field_bits[p]) - 1)
            field_max = ((wide[:, self.word[p]] >> np.uint64(self.shift[p])) & mask).max(
                initial=np.uint64(0))
            best = max(best, int(field_max))
        return best


def fast_path_applies(net: Net) -> bool:
    """Whether the bitset representation can start: an ordinary net, a 1-safe initial marking."""
    return net.is_ordinary and net.initial.is_safe()


# -- the search ------------------------------------------------------------------------


class Overflow(Exception):
    """Internal: a count outgrew its guessed field; the search restarts with wider fields."""

    def __init__(self, places: Sequence[int]) -> None:
        super().__init__(f"places {list(places)} outgrew their fields")
        self.places = list(places)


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
        self.seconds = 0.0

    # -- bookkeeping -------------------------------------------------------------------

    def _held(self) -> int:
        held = self.visited.nbytes + sum(a.nbytes for a in self.levels)
        held += sum(a.nbytes for a in self.skips.values())
        return held + sum(a.nbytes for a in self.parents) + sum(a.nbytes for a in self.via)

    def _memory(self, extra: int = 0) -> int:
        """Bytes this search holds: resident growth, or its arrays where those say more."""
        grown = resident_bytes() - self.resident_at_start
        return max(grown, self._held() + extra)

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
        self.peak_bytes = max(self.peak_bytes, self._memory())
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
