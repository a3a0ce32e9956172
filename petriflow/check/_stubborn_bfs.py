"""The stubborn-set reduced breadth-first search, vectorised: stubborn sets of whole levels at once.

The conditions are Valmari's ("Stubborn sets for reduced state space generation", 1990),
in Schmidt's formulation for place/transition nets ("Stubborn sets for standard
properties", 1999), as :mod:`petriflow.check._stubborn` states them with read arcs: a set
``S`` of transitions is stubborn in ``m`` when it holds an enabled transition, and

- **(D1)** for every enabled ``t`` in ``S`` it holds every transition that can disable
  ``t`` or that ``t`` can disable (the consumers of ``pre(t) ∪ read(t)``, the readers of
  ``pre(t)``);
- **(D2)** for every disabled ``t`` in ``S`` it holds every producer of one *scapegoat*
  place that has too few tokens for ``t``.

Firing only the enabled members of a stubborn set in every marking keeps every reachable
dead marking reachable, whatever order the reduced graph is searched in (Valmari's
theorem), and the dead markings found are real ones.

**Batching.**  The sequential search picks each scapegoat by how few transitions it would
add to the set built so far, so a closure depends on the order it is built in.  Here the
scapegoat of a disabled ``t`` in ``m`` depends on ``(m, t)`` only: the first place, in an
order fixed per transition (fewest producers first, then by index), that holds too few
tokens.  Any insufficient place satisfies (D2), so the sets stay stubborn; and the
closure of a seed becomes plain reachability in a graph over transitions that ``m``
alone determines (``t → dependent(t)`` if enabled, ``t → producers(scapegoat(m, t))``
otherwise).  So the closures of every enabled seed of every marking of a chunk grow
together, one level of that reachability per round of array operations over a
``(closures, transitions)`` table, from tables computed once per net (the dependents and
producers as flat index arrays).  As in the sequential search, the closure with the
fewest enabled members wins (ties: the lowest seed), and a closure that grows to all the
enabled transitions stops growing.

The search itself is the explorer's level-synchronous one (its marking representations,
keys and visited set), with a parent and a transition kept per state for the traces, which
are shortest within the reduced graph only.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from petriflow.check._bounds import UNBOUNDED, may_grow_without_bound
from petriflow.check._markings import Collision, _Bits, _Counts, _KeySet, _Rep
from petriflow.check._result import Result, Stats, Trace, Verdict
from petriflow.nets import Marking, Net

__all__ = ["reduced_search"]

Array = npt.NDArray[Any]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]
Terminal = Callable[[Marking], bool]

#: Seeds tried per marking: the enabled transitions with the fewest dependents.
_SEEDS = 3
#: Cells of the ``(closures, transitions)`` tables one chunk may hold.
_CHUNK_CELLS = 1 << 21


class _LeftSafeWorld(Exception):
    """A firing put a second token on a place of a bitset row: restart on token counts."""


def _csr(lists: list[list[int]]) -> tuple[IntArray, IntArray]:
    indptr = np.zeros(len(lists) + 1, dtype=np.int64)
    indptr[1:] = np.cumsum([len(x) for x in lists])
    flat = np.fromiter((v for x in lists for v in x), dtype=np.int64, count=int(indptr[-1]))
    return indptr, flat


def _gather(indptr: IntArray, flat: IntArray, codes: IntArray) -> tuple[IntArray, IntArray]:
    """For each ``codes[i]``, the entries of its list: ``(i repeated, entry)``."""
    starts = indptr[codes]
    lengths = indptr[codes + 1] - starts
    total = int(lengths.sum())
    owner = np.repeat(np.arange(len(codes), dtype=np.int64), lengths)
    if total == 0:
        return owner, owner
    offsets = np.arange(total, dtype=np.int64) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    return owner, flat[np.repeat(starts, lengths) + offsets]


class _Tables:
    """What the stubborn sets of a net need, computed once."""

    def __init__(self, net: Net) -> None:
        n_t, n_p = len(net.transitions), len(net.places)
        self.n_t = n_t
        dependent: list[list[int]] = []
        for t in range(n_t):
            deps: set[int] = set()
            for p, _ in net.pre[t]:
                deps.update(net.consumers[p])
                deps.update(net.readers[p])
            for p, _ in net.read[t]:
                deps.update(net.consumers[p])
            deps.discard(t)
            dependent.append(sorted(deps))
        # One list per code: a transition's dependents (code t), a place's producers
        # (code n_t + p).
        self.indptr, self.flat = _csr(dependent + [list(ts) for ts in net.producers])
        need = np.asarray(net.need_matrix, dtype=np.int64).reshape(n_t, n_p) if n_t else \
            np.zeros((0, n_p), dtype=np.int64)
        # the places each transition needs, by index, read off the nonzero entries at once
        # (indexing the matrix place by place costs a numpy call each)
        needed: list[list[int]] = [[] for _ in range(n_t)]
        for t, p in zip(*(a.tolist() for a in np.nonzero(need)), strict=True):
            needed[t].append(p)
        order = [sorted(places, key=lambda p: (len(net.producers[p]), p)) for places in needed]
        width = max((len(o) for o in order), default=0)
        #: Seeds are tried fewest dependents first (then by index).
        self.by_rank = np.asarray(sorted(range(n_t), key=lambda t: (len(dependent[t]), t)),
                                  dtype=np.int64)
        self.rank = np.empty(n_t, dtype=np.int64)
        self.rank[self.by_rank] = np.arange(n_t, dtype=np.int64)
        self.scape_place = np.full((n_t, max(1, width)), -1, dtype=np.int64)
        self.scape_need = np.zeros((n_t, max(1, width)), dtype=np.int64)
        for t, places in enumerate(order):
            self.scape_place[t, : len(places)] = places
            self.scape_need[t, : len(places)] = need[t, places]

    def scapegoats(self, counts: IntArray, rows: IntArray, ts: IntArray) -> IntArray:
        """The scapegoat place of each disabled ``ts[i]`` in marking ``counts[rows[i]]``."""
        out = np.full(len(ts), -1, dtype=np.int64)
        for k in range(self.scape_place.shape[1]):
            p = self.scape_place[ts, k]
            short = (p >= 0) & (out < 0)
            short &= counts[rows, np.maximum(p, 0)] < self.scape_need[ts, k]
            out[short] = p[short]
        if (out < 0).any():
            raise AssertionError("a disabled transition lacks no tokens")
        return out

    def seeds(self, enabled: BoolArray) -> tuple[IntArray, IntArray]:
        """Per row, its ``_SEEDS`` enabled transitions of fewest dependents: ``(row, seed)``,
        by row, then rank."""
        by_rank = enabled[:, self.by_rank]
        first = by_rank & (np.cumsum(by_rank, axis=1, dtype=np.int32) <= _SEEDS)
        row_of, position = np.nonzero(first)
        return row_of.astype(np.int64), self.by_rank[position]

    def stubborn(self, enabled: BoolArray, counts: IntArray) -> BoolArray:
        """Per row of ``enabled`` (a row enables something), the enabled members of a small
        stubborn set."""
        n_rows, n_t = enabled.shape
        row_of, seed = self.seeds(enabled)
        n_jobs = len(seed)
        jobs = np.arange(n_jobs, dtype=np.int64)
        # Flat (job, transition) cells: 2-D fancy indexing costs several times more.
        members = np.zeros(n_jobs * n_t, dtype=np.bool_)
        # Only cells written in a round are read back in it: no need to clear.
        stamp = np.empty(n_jobs * n_t, dtype=np.int64)
        flat_enabled = enabled.ravel()
        members[jobs * n_t + seed] = True
        width = enabled.sum(axis=1)
        count = np.ones(n_jobs, dtype=np.int64)
        full = count >= width[row_of]
        # A closure's key orders it against its row's others: fewer enabled members
        # first, then the better-ranked seed (jobs come in rank order within a row).
        best = np.full(n_rows, np.iinfo(np.int64).max, dtype=np.int64)
        # The bookkeeping of a round touches only the jobs still growing, not all of them.
        grown = np.full(n_jobs, -1, dtype=np.int64)
        kept = np.full(n_jobs, -1, dtype=np.int64)
        growing = jobs[~full]
        fj, ft = growing, seed[~full]
        rounds = 0
        while len(fj):
            rows = row_of[fj]
            codes = ft.copy()
            off = np.flatnonzero(~flat_enabled[rows * n_t + ft])
            if len(off):
                codes[off] = n_t + self.scapegoats(counts, rows[off], ft[off])
            owner, target = _gather(self.indptr, self.flat, codes)
            nj = fj[owner]
            cell = nj * n_t + target
            fresh = ~members[cell]
            nj, target, cell = nj[fresh], target[fresh], cell[fresh]
            # One pair per cell: the last writer keeps it.
            ids = np.arange(1, len(cell) + 1, dtype=np.int64)
            stamp[cell] = ids
            once = stamp[cell] == ids
            nj, target, cell = nj[once], target[once], cell[once]
            members[cell] = True
            added = nj[flat_enabled[row_of[nj] * n_t + target]]
            if len(added) > n_jobs // 4:
                count += np.bincount(added, minlength=n_jobs)
            elif len(added):
                np.add.at(count, added, 1)
            grown[nj] = rounds
            # A job that added nothing has its closure: it competes for its row.
            done = growing[grown[growing] != rounds]
            if len(done):
                np.minimum.at(best, row_of[done], count[done] * n_jobs + done)
            growing = growing[grown[growing] == rounds]
            # A closure with every enabled transition is no reduction, and counts only
            # grow: one already behind a finished closure of its row cannot win.
            go_on = count[growing] < width[row_of[growing]]
            full[growing[~go_on]] = True
            growing = growing[go_on]
            growing = growing[count[growing] * n_jobs + growing < best[row_of[growing]]]
            kept[growing] = rounds
            keep = kept[nj] == rounds
            fj, ft = nj[keep], target[keep]
            rounds += 1
        chosen = enabled.copy()
        won = best < np.iinfo(np.int64).max
        winners = best[won] % n_jobs
        picked = members.reshape(n_jobs, n_t)[winners] & enabled[won]
        chosen[won] = picked
        return chosen


def _enabled(rep: _Rep, rows: Array) -> BoolArray:
    if isinstance(rep, _Bits):
        if rep.width == 1:
            need = rep.need1
            return np.asarray((rows[:, None] & need) == need, dtype=np.bool_)
        out = (rows[:, 0, None] & rep.need[:, 0]) == rep.need[:, 0]
        for w in range(1, rep.width):
            out &= (rows[:, w, None] & rep.need[:, w]) == rep.need[:, w]
        return np.asarray(out, dtype=np.bool_)
    if isinstance(rep, _Counts):
        return np.asarray((rows[:, None, :] >= rep.need).all(axis=2), dtype=np.bool_)
    raise AssertionError(f"unknown representation {rep!r}")


def _fire(rep: _Rep, rows: Array, source: IntArray, transition: IntArray) -> Array:
    if isinstance(rep, _Bits):
        if rep.width == 1:
            kept = rows[source] & rep.keep1[transition]
            post = rep.post1[transition]
            if ((kept & post) != 0).any():
                raise _LeftSafeWorld
            return kept | post
        kept_rows: Array = np.take(rows, source, axis=0) & np.take(rep.keep, transition, axis=0)
        post_rows: Array = np.take(rep.post, transition, axis=0)
        if ((kept_rows & post_rows) != 0).any():
            raise _LeftSafeWorld
        return kept_rows | post_rows
    if isinstance(rep, _Counts):
        moved: Array = np.take(rows, source, axis=0) + np.take(rep.delta, transition, axis=0)
        return moved
    raise AssertionError(f"unknown representation {rep!r}")


def _search(
    net: Net,
    rep: _Rep,
    tables: _Tables,
    terminal: Terminal | None,
    max_states: int | None,
    timeout: float | None,
    max_memory: int | None,
    started: float,
    tick: Callable[[int], None] | None,
    cover: bool = False,
) -> Result:
    deadline = None if timeout is None else started + timeout
    n_t, n_p = len(net.transitions), len(net.places)
    levels: list[Array] = [rep.initial(net)]
    parents: list[IntArray] = []
    via: list[IntArray] = []
    visited = _KeySet(rep.keying)
    visited.add(levels[0])
    states, edges, full_rows = 1, 0, 0
    seen = np.zeros(n_t, dtype=np.bool_)
    peak = 0

    stored = [levels[0].nbytes]

    def held() -> int:
        return visited.nbytes + stored[0]

    def stats() -> Stats:
        return Stats(states, edges, time.monotonic() - started, max(peak, held()),
                     "explicit+por")

    def details() -> dict[str, object]:
        names = tuple(net.transitions[t].name for t in np.flatnonzero(seen))
        return {"proviso": False, "fully_expanded": full_rows, "enabled": names,
                "shortest": False, "levels": len(levels)}

    def stopped(reason: str) -> Result:
        reached = f"{reason} after {states} states, {edges} edges (reduced)"
        return Result("deadlock", Verdict.INCONCLUSIVE, stats(), reason=reached,
                      details=details())

    per_row = max(1, _CHUNK_CELLS // max(1, n_t * _SEEDS))
    while True:
        level = len(levels) - 1
        frontier = levels[level]
        parts: list[Array] = []
        part_parents: list[IntArray] = []
        part_via: list[IntArray] = []
        for lo in range(0, len(frontier), per_row):
            rows = rep.rows(frontier[lo: lo + per_row])
            enabled = _enabled(rep, rows)
            seen |= enabled.any(axis=0)
            live = enabled.any(axis=1)
            if not live.all():
                dead = np.flatnonzero(~live)
                counts = rep.counts(rows[dead])[:, :n_p]
                for i, row in zip(dead.tolist(), counts, strict=True):
                    marking = Marking(int(n) for n in row)
                    if terminal is None or not terminal(marking):
                        steps = _steps(parents, via, level, lo + i)
                        return Result("deadlock", Verdict.VIOLATED, stats(),
                                      trace=Trace(net, steps, marking), details=details())
            if live.any():
                alive = np.flatnonzero(live)
                en = enabled[alive]
                counts = rep.counts(rows[alive])
                chosen = tables.stubborn(en, counts)
                full_rows += int((chosen == en).all(axis=1).sum())
                src, t = np.nonzero(chosen)
                src = alive[src]
                successors = _fire(rep, rows, src, t)
                edges += len(t)
                keys = rep.keys(successors)
                order = rep.keying.order(keys)
                skeys = np.take(keys, order, axis=0)
                first = rep.keying.firsts(skeys)
                skeys, order = skeys[first], order[first]
                fresh = visited.fresh(skeys)
                parts.append(skeys[fresh])
                part_parents.append(lo + src[order[fresh]])
                part_via.append(t[order[fresh]].astype(np.int64))
            now = held() + sum(p.nbytes for p in parts)
            peak = max(peak, now)
            if max_memory is not None and now > max_memory:
                return stopped(f"max_memory={max_memory} bytes reached")
            if deadline is not None and time.monotonic() > deadline:
                return stopped(f"timeout={timeout:g} s reached")
            if tick is not None:
                tick(states)
        if not parts:
            return Result("deadlock", Verdict.HOLDS, stats(), details=details())
        merged = np.concatenate(parts)
        order = rep.keying.order(merged)
        smerged = np.take(merged, order, axis=0)
        first = rep.keying.firsts(smerged)
        new = smerged[first]
        if len(new) == 0:
            return Result("deadlock", Verdict.HOLDS, stats(), details=details())
        new_parents = np.concatenate(part_parents)[order[first]]
        new_via = np.concatenate(part_via)[order[first]]
        if max_states is not None and states + len(new) > max_states:
            keep = max_states - states
            levels.append(new[:keep])
            parents.append(new_parents[:keep])
            via.append(new_via[:keep])
            states += keep
            return stopped(f"max_states={max_states} reached")
        if cover and _covers_an_ancestor(rep, levels, parents, new, new_parents):
            return stopped(UNBOUNDED)
        levels.append(new)
        parents.append(new_parents)
        via.append(new_via)
        visited.add(new)
        states += len(new)
        stored[0] += new.nbytes + new_parents.nbytes + new_via.nbytes


def _covers_an_ancestor(rep: _Rep, levels: list[Array], parents: list[IntArray], new: Array,
                        new_parents: IntArray) -> bool:
    """Whether a marking of the new level (each differs from every stored one) covers its
    parent or an ancestor: by Dickson's lemma every infinite path of the search tree has
    one, so a search with this test ends on every net (Karp and Miller, 1969)."""
    counts = rep.counts(rep.rows(new))
    at = new_parents
    for level in range(len(levels) - 1, -1, -1):
        ancestors = rep.counts(rep.rows(np.take(levels[level], at, axis=0)))
        if (counts >= ancestors).all(axis=1).any():
            return True
        if level:
            at = np.take(parents[level - 1], at)
    return False


def _steps(parents: list[IntArray], via: list[IntArray], level: int, index: int
           ) -> tuple[int, ...]:
    steps: list[int] = []
    for d in range(level, 0, -1):
        steps.append(int(via[d - 1][index]))
        index = int(parents[d - 1][index])
    steps.reverse()
    return tuple(steps)


def reduced_search(
    net: Net,
    *,
    terminal: Terminal | None = None,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    tick: Callable[[int], None] | None = None,
) -> Result:
    """The stubborn-set reduced breadth-first search for a deadlock, a level at a time.

    Bitset rows where the net is ordinary and its initial marking 1-safe (a firing that
    would put a second token on a place restarts the search on token counts), hashed keys
    (byte keys after a hash collision).  Arguments as for
    :func:`~petriflow.check.find_deadlock_por` (without the proviso).
    """
    started = time.monotonic()
    tables = _Tables(net)
    bits = net.is_ordinary and net.initial.is_safe()
    for use_bits in ((True, False) if bits else (False,)):
        # a bitset search ends (a 1-safe net has finitely many markings); on counts one
        # ends for sure only where an invariant bounds the net, or with a covering test
        cover = not use_bits and may_grow_without_bound(net)
        for hashed in (True, False):
            rep: _Rep = _Bits(net, hashed) if use_bits else _Counts(net, hashed)
            try:
                return _search(net, rep, tables, terminal, max_states, timeout, max_memory,
                               started, tick, cover)
            except Collision:
                continue
            except _LeftSafeWorld:
                break
    raise AssertionError(f"no representation could search net {net.name!r}")

