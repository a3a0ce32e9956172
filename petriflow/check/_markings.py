"""How the breadth-first search holds markings: as rows of numpy arrays, keyed for sorting.

The representations (bitset, packed counts, int64 counts; see
:mod:`petriflow.check._explore` for when each is chosen) fire whole blocks of rows at
once; the keyings turn rows into sortable keys (the row itself, its bytes, or a 64-bit
hash checked row against row, so that a collision is never a merge).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from petriflow.errors import CheckError
from petriflow.nets import Net

Array = npt.NDArray[Any]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

#: From this many rows on, a multi-word bitset block is expanded transition by transition:
#: below it the per-transition calls cost more than testing every word of every pair.
_SPARSE_ROWS = 512
#: The largest token count of the count representation (its rows are ``int64``).
_MAX_COUNT = 2**63 - 1


class Overflow(Exception):
    """Internal: a count outgrew its guessed field; the search restarts with wider fields."""

    def __init__(self, places: Sequence[int]) -> None:
        super().__init__(f"places {list(places)} outgrew their fields")
        self.places = list(places)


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
