"""The machinery behind :mod:`petriflow.check.equivalence` and :func:`~petriflow.check.tau_reduce`.

Everything here works on plain arrays (``n`` states, transitions ``src``, ``lab``, ``dst``
with label 0 internal) so that the public modules stay thin.

Partition refinement (:func:`refine`) follows the signature formulation of Blom and Orzan
("A distributed algorithm for strong bisimulation reduction of state spaces", 2002;
"Distributed branching bisimulation reduction of state spaces", 2003): the signature of a
state is the set of ``(label, block of target)`` pairs it can reach, for branching
bisimulation through *inert* internal steps (internal steps inside its own block), as in
the stability condition of Groote and Vaandrager ("An efficient algorithm for branching
bisimulation and stuttering equivalence", ICALP 1990).  A block whose members disagree is
split.  Instead of recomputing every signature in rounds, only *dirty* states (those with a
successor that changed block) and their inert ancestors are recomputed, and a split keeps
the largest part under the old block number so that only the predecessors of the smaller
parts become dirty (the "process the smaller half" rule of Hopcroft and of Paige and
Tarjan, "Three partition refinement algorithms", 1987).  A split costs at most one pass
over the blocks it makes dirty, so the at most n splits stay within the O(n·m) passes of
Groote and Vaandrager (set unions of signatures on top); on chains and cycles the work per
split is proportional to the states that move. Branching refinement needs an LTS without
internal cycles: callers first merge internal strongly connected components
(:func:`tau_sccs`), whose states are branching bisimilar.

:func:`solve_game` explains a difference: it plays the bisimulation game on pairs of
blocks of the final partition (every pair of distinct blocks is won by the attacker) and
computes by backward induction the fewest rounds in which the attacker wins, with the
moves that achieve it; the witness formula is the Hennessy-Milner formula of that winning
strategy (Cleaveland, "On automatically explaining bisimulation inequivalence", CAV 1990).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__: list[str] = []

IntArray = npt.NDArray[np.int64]
Arrays = tuple[int, int, IntArray, IntArray, IntArray]

LEFT = "left"
RIGHT = "right"


def _graph(n: int, src: IntArray, dst: IntArray) -> sp.csr_matrix:
    # scipy is imported on first use: it takes most of a second to load, and a check
    # that proves a net's deadlock freedom never builds a graph of its states.
    import scipy.sparse as sp

    data = np.ones(len(src), dtype=np.int8)
    return sp.csr_matrix((data, (src, dst)), shape=(n, n))


def _dedupe(src: IntArray, lab: IntArray, dst: IntArray) -> tuple[IntArray, IntArray, IntArray]:
    if not len(src):
        return src, lab, dst
    rows = np.unique(np.stack([src, lab, dst], axis=1), axis=0)
    return rows[:, 0].copy(), rows[:, 1].copy(), rows[:, 2].copy()


def bfs_renumber(n: int, initial: int, src: IntArray, lab: IntArray, dst: IntArray) -> Arrays:
    """Keep the states reachable from ``initial``, numbered in breadth-first order."""
    from scipy.sparse import csgraph

    order = csgraph.breadth_first_order(
        _graph(n, src, dst), initial, directed=True, return_predecessors=False
    )
    mapping = np.full(n, -1, dtype=np.int64)
    mapping[order] = np.arange(len(order), dtype=np.int64)
    keep = mapping[src] >= 0
    s, lab_kept, d = _dedupe(mapping[src[keep]], lab[keep], mapping[dst[keep]])
    return len(order), 0, s, lab_kept, d


def tau_sccs(n: int, src: IntArray, lab: IntArray, dst: IntArray) -> IntArray:
    """The strongly connected component of every state in the graph of internal steps."""
    from scipy.sparse import csgraph

    tau = lab == 0
    _, comp = csgraph.connected_components(
        _graph(n, src[tau], dst[tau]), directed=True, connection="strong"
    )
    return np.asarray(comp, dtype=np.int64)


def inert_components(
    n: int, src: IntArray, lab: IntArray, dst: IntArray, block: Sequence[int]
) -> IntArray:
    """Groups of states joined by internal steps that stay inside one block."""
    blocks = np.asarray(block, dtype=np.int64)
    from scipy.sparse import csgraph

    inert = (lab == 0) & (blocks[src] == blocks[dst])
    _, comp = csgraph.connected_components(
        _graph(n, src[inert], dst[inert]), directed=False
    )
    return np.asarray(comp, dtype=np.int64)


def quotient(
    groups: IntArray, initial: int, src: IntArray, lab: IntArray, dst: IntArray
) -> Arrays:
    """Merge the states of each group (groups numbered 0..k-1); internal self-loops go."""
    s, d = groups[src], groups[dst]
    keep = (lab != 0) | (s != d)
    s, lab_kept, d = _dedupe(s[keep], lab[keep], d[keep])
    n = int(groups.max()) + 1 if len(groups) else 0
    return n, int(groups[initial]), s, lab_kept, d


def union(
    first: tuple[int, IntArray, IntArray, IntArray],
    second: tuple[int, IntArray, IntArray, IntArray],
) -> tuple[int, IntArray, IntArray, IntArray]:
    """The disjoint union: the states of ``second`` follow those of ``first``."""
    n1, s1, l1, d1 = first
    n2, s2, l2, d2 = second
    return (
        n1 + n2,
        np.concatenate([s1, s2 + n1]),
        np.concatenate([l1, l2]),
        np.concatenate([d1, d2 + n1]),
    )


def csr(n: int, key: IntArray, *columns: IntArray) -> tuple[list[int], list[list[int]]]:
    order = np.argsort(key, kind="stable")
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(key, minlength=n), out=ptr[1:])
    return ptr.tolist(), [c[order].tolist() for c in columns]


@dataclass(frozen=True, slots=True)
class Partition:
    """The coarsest stable partition: ``block`` of every state and each block's signature.

    A signature code is ``label + n_labels * target block``.
    """

    block: list[int]
    signature: list[frozenset[int]]
    n_labels: int

    def moves(self, b: int) -> dict[int, frozenset[int]]:
        """The moves of block ``b``: label to the set of target blocks."""
        found: dict[int, set[int]] = {}
        for code in self.signature[b]:
            found.setdefault(code % self.n_labels, set()).add(code // self.n_labels)
        return {a: frozenset(targets) for a, targets in found.items()}


def refine(
    n: int,
    src: IntArray,
    lab: IntArray,
    dst: IntArray,
    *,
    branching: bool,
    n_labels: int | None = None,
) -> Partition:
    """The coarsest strong (or, with ``branching``, branching) bisimulation partition.

    With ``branching`` the graph of internal steps must be acyclic.
    """
    L = n_labels if n_labels is not None else (int(lab.max()) + 1 if len(lab) else 1)
    out_ptr, (out_lab, out_dst) = csr(n, src, lab, dst)
    in_ptr, (in_src,) = csr(n, dst, src)
    tau = lab == 0
    tau_in_ptr, (tau_in_src,) = csr(n, dst[tau], src[tau])

    block = [0] * n
    members: list[set[int]] = [set(range(n))]
    empty: frozenset[int] = frozenset()
    block_sig: list[frozenset[int]] = [empty]
    sig: list[frozenset[int]] = [empty] * n
    dirty: dict[int, set[int]] = {0: set(range(n))} if n else {}

    while dirty:
        x, seeds = dirty.popitem()
        if branching:
            affected = _inert_ancestors(seeds, x, block, tau_in_ptr, tau_in_src)
            _branching_signatures(
                affected, x, block, sig, L, out_ptr, out_lab, out_dst, tau_in_ptr, tau_in_src
            )
        else:
            affected = seeds
            for s in affected:
                sig[s] = frozenset(
                    [out_lab[i] + L * block[out_dst[i]] for i in range(out_ptr[s], out_ptr[s + 1])]
                )
        groups: dict[frozenset[int], list[int]] = {}
        for s in affected:
            groups.setdefault(sig[s], []).append(s)
        rest = len(members[x]) - len(affected)
        old = block_sig[x]
        sizes = {key: len(states) for key, states in groups.items()}
        if rest:
            sizes[old] = sizes.get(old, 0) + rest
        keep = max(sizes, key=lambda key: sizes[key])
        if len(sizes) == 1:
            # Share one signature object among the members: it saves memory on big blocks.
            for s in affected:
                sig[s] = keep
            block_sig[x] = keep
            continue
        moved: list[int] = []
        for key, states in groups.items():
            if key == keep:
                continue
            part = states
            if key == old and rest:
                part = [s for s in members[x] if s not in affected or sig[s] == old]
            moved.extend(_move(part, key, x, block, members, block_sig, sig, dirty, branching))
        if rest and old != keep and old not in groups:
            part = [s for s in members[x] if s not in affected]
            moved.extend(_move(part, old, x, block, members, block_sig, sig, dirty, branching))
        for s in groups.get(keep, ()):
            sig[s] = keep
        block_sig[x] = keep
        for t in moved:
            for i in range(in_ptr[t], in_ptr[t + 1]):
                p = in_src[i]
                dirty.setdefault(block[p], set()).add(p)
    return Partition(block, block_sig, L)


def _move(
    part: list[int],
    key: frozenset[int],
    x: int,
    block: list[int],
    members: list[set[int]],
    block_sig: list[frozenset[int]],
    sig: list[frozenset[int]],
    dirty: dict[int, set[int]],
    branching: bool,
) -> list[int]:
    b = len(members)
    moving = set(part)
    members.append(moving)
    members[x] -= moving
    block_sig.append(key)
    for s in part:
        block[s] = b
        sig[s] = key
    if branching:
        # A state's own block decides which of its internal steps are inert.
        dirty[b] = set(moving)
    return part


def _inert_ancestors(
    seeds: set[int], x: int, block: list[int], tau_in_ptr: list[int], tau_in_src: list[int]
) -> set[int]:
    found = set(seeds)
    stack = list(seeds)
    while stack:
        t = stack.pop()
        for i in range(tau_in_ptr[t], tau_in_ptr[t + 1]):
            s = tau_in_src[i]
            if s not in found and block[s] == x:
                found.add(s)
                stack.append(s)
    return found


def _branching_signatures(
    affected: set[int],
    x: int,
    block: list[int],
    sig: list[frozenset[int]],
    L: int,
    out_ptr: list[int],
    out_lab: list[int],
    out_dst: list[int],
    tau_in_ptr: list[int],
    tau_in_src: list[int],
) -> None:
    # Signatures flow backwards along inert steps, so compute them in reverse topological
    # order of the inert steps among the affected states (Kahn's algorithm).
    pending: dict[int, int] = {}
    ready: list[int] = []
    for s in affected:
        count = 0
        for i in range(out_ptr[s], out_ptr[s + 1]):
            if out_lab[i] == 0 and out_dst[i] in affected:
                count += 1
        if count:
            pending[s] = count
        else:
            ready.append(s)
    done = 0
    while ready:
        s = ready.pop()
        done += 1
        acc: set[int] = set()
        for i in range(out_ptr[s], out_ptr[s + 1]):
            a, t = out_lab[i], out_dst[i]
            if a == 0 and block[t] == x:
                acc |= sig[t]
            else:
                acc.add(a + L * block[t])
        sig[s] = frozenset(acc)
        for i in range(tau_in_ptr[s], tau_in_ptr[s + 1]):
            p = tau_in_src[i]
            if p in pending:
                pending[p] -= 1
                if not pending[p]:
                    del pending[p]
                    ready.append(p)
    if done != len(affected):
        raise AssertionError("branching refinement met a cycle of internal steps")


def saturate(n: int, src: IntArray, lab: IntArray, dst: IntArray) -> tuple[IntArray, ...]:
    """The weak transitions: ``tau`` for ``tau*`` (reflexive), ``a`` for ``tau* a tau*``.

    The graph of internal steps must be acyclic.
    """
    out_ptr, (out_lab, out_dst) = csr(n, src, lab, dst)
    tau = lab == 0
    tau_in_ptr, (tau_in_src,) = csr(n, dst[tau], src[tau])
    closure: list[frozenset[int]] = [frozenset()] * n
    pending = np.bincount(src[tau], minlength=n).tolist()
    ready = [s for s in range(n) if not pending[s]]
    while ready:
        s = ready.pop()
        acc = {s}
        for i in range(out_ptr[s], out_ptr[s + 1]):
            if out_lab[i] == 0:
                acc |= closure[out_dst[i]]
        closure[s] = frozenset(acc)
        for i in range(tau_in_ptr[s], tau_in_ptr[s + 1]):
            p = tau_in_src[i]
            pending[p] -= 1
            if not pending[p]:
                ready.append(p)
    if any(pending):
        raise AssertionError("saturation met a cycle of internal steps")
    # "a tau*" from each state, then "tau*" in front of it.
    after: list[dict[int, set[int]]] = []
    for s in range(n):
        moves: dict[int, set[int]] = {}
        for i in range(out_ptr[s], out_ptr[s + 1]):
            if out_lab[i]:
                moves.setdefault(out_lab[i], set()).update(closure[out_dst[i]])
        after.append(moves)
    s_out: list[int] = []
    l_out: list[int] = []
    d_out: list[int] = []
    for s in range(n):
        reach = closure[s]
        s_out.extend([s] * len(reach))
        l_out.extend([0] * len(reach))
        d_out.extend(reach)
        weak: dict[int, set[int]] = {}
        for u in reach:
            for a, targets in after[u].items():
                weak.setdefault(a, set()).update(targets)
        for a, targets in weak.items():
            s_out.extend([s] * len(targets))
            l_out.extend([a] * len(targets))
            d_out.extend(targets)
    return (
        np.array(s_out, dtype=np.int64),
        np.array(l_out, dtype=np.int64),
        np.array(d_out, dtype=np.int64),
    )


Pair = tuple[int, int]


@dataclass(frozen=True, slots=True)
class Move:
    """An attacker move from a pair of blocks: ``side`` moves ``label`` to ``target``.

    ``responses`` are the pairs the defender can answer with (none: it cannot answer).
    """

    side: str
    label: int
    target: int
    responses: tuple[Pair, ...]


@dataclass(frozen=True, slots=True)
class Strategy:
    """The attacker's fastest win from every explored pair: rounds and the move to play."""

    rounds: dict[Pair, int]
    best: dict[Pair, Move]

    def play(self, start: Pair) -> list[tuple[Pair, Move]]:
        """The line of play when the defender always picks its most resistant answer."""
        line: list[tuple[Pair, Move]] = []
        pair = start
        while True:
            move = self.best[pair]
            line.append((pair, move))
            if not move.responses:
                return line
            pair = max(move.responses, key=lambda r: self.rounds[r])


Moves = Callable[[int], dict[int, frozenset[int]]]


def _attacks(pair: Pair, moves_of: Moves) -> Iterable[Move]:
    p, q = pair
    mp, mq = moves_of(p), moves_of(q)
    for side, mine, theirs in ((LEFT, mp, mq), (RIGHT, mq, mp)):
        for a, targets in sorted(mine.items()):
            answers = theirs.get(a, frozenset())
            for c in sorted(targets - answers):
                if side == LEFT:
                    responses = tuple((c, d) for d in sorted(answers))
                else:
                    responses = tuple((d, c) for d in sorted(answers))
                yield Move(side, a, c, responses)


def solve_game(moves_of: Moves, start: Pair) -> Strategy:
    """Backward induction on the pairs reachable from ``start`` through attacker moves.

    ``moves_of(b)`` are the moves of block ``b`` in a minimal quotient, where the attacker
    wins from every pair of distinct blocks.
    """
    owner: list[Pair] = []
    move_list: list[Move] = []
    remaining: list[int] = []
    waiting: dict[Pair, list[int]] = {}
    rounds: dict[Pair, int] = {}
    best: dict[Pair, Move] = {}
    seen = {start}
    frontier = deque([start])
    resolved: deque[Pair] = deque()
    while frontier:
        pair = frontier.popleft()
        for move in _attacks(pair, moves_of):
            m = len(move_list)
            move_list.append(move)
            owner.append(pair)
            distinct = set(move.responses)
            remaining.append(len(distinct))
            if not distinct and pair not in rounds:
                rounds[pair] = 1
                best[pair] = move
                resolved.append(pair)
            for r in distinct:
                waiting.setdefault(r, []).append(m)
                if r not in seen:
                    seen.add(r)
                    frontier.append(r)
    # Pairs are settled in order of rounds, so the last answer to settle a move is its
    # most resistant one and the first move to settle a pair is its fastest win.
    while resolved:
        pair = resolved.popleft()
        for m in waiting.get(pair, ()):
            remaining[m] -= 1
            if not remaining[m]:
                o = owner[m]
                if o not in rounds:
                    rounds[o] = rounds[pair] + 1
                    best[o] = move_list[m]
                    resolved.append(o)
    if len(rounds) != len(seen):
        raise AssertionError("a pair of distinct blocks of a minimal quotient was not won")
    return Strategy(rounds, best)
