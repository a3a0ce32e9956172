"""Labelled transition systems: the behaviour of a net as seen through an observation.

An :class:`LTS` is a frozen value: ``n_states`` states numbered from 0, an ``initial``
state, and transitions as three parallel numpy arrays ``src``, ``label``, ``dst`` whose
labels index the table ``labels``; ``labels[0]`` is always the internal label :data:`TAU`.
Transitions form a set: the constructor sorts them and drops duplicates, and two LTSs with
the same transitions (by label name) are equal whatever order or label numbering they
were given in.

:func:`lts_from_net` builds one from a net's reachability graph and an observation map;
:func:`tau_reduce` removes what an observer cannot see without changing what the system
can do (the result is branching bisimilar to its input, see
:mod:`petriflow.check.equivalence`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from petriflow.check import _bisim
from petriflow.check._explore import reachability_graph
from petriflow.check._reduce import reduced_graph
from petriflow.errors import CheckError

if TYPE_CHECKING:
    from petriflow.nets import Net

__all__ = ["LTS", "TAU", "lts_from_net", "tau_reduce"]

TAU = "tau"
"""The internal label: a step an observer does not see.  It is label 0 of every LTS."""

IntArray = npt.NDArray[np.int64]
_REPR_LIMIT = 20


def _frozen(values: object) -> IntArray:
    array = np.array(values, dtype=np.int64).reshape(-1)
    array.flags.writeable = False
    return array


class LTS:
    """A finite labelled transition system.

    ``LTS(n_states, initial, src, label, dst, labels)`` takes the arrays and label table
    directly (checked, then sorted and deduplicated); :meth:`from_transitions` takes
    ``(src, label name, dst)`` triples.  ``complete`` is false when the LTS was cut off by a
    budget (``reason`` says which): its last states miss successors, so no equivalence is
    decided on it.

    >>> lts = LTS.from_transitions([(0, "a", 1), (1, TAU, 0)])
    >>> lts.n_states, lts.labels, list(lts.transitions())
    (2, ('tau', 'a'), [(0, 'a', 1), (1, 'tau', 0)])
    """

    __slots__ = ("complete", "dst", "initial", "label", "labels", "n_states", "reason", "src")

    n_states: int
    initial: int
    src: IntArray
    label: IntArray
    dst: IntArray
    labels: tuple[str, ...]
    complete: bool
    reason: str | None

    def __init__(
        self,
        n_states: int,
        initial: int,
        src: Sequence[int] | IntArray,
        label: Sequence[int] | IntArray,
        dst: Sequence[int] | IntArray,
        labels: Sequence[str] = (TAU,),
        *,
        complete: bool = True,
        reason: str | None = None,
    ) -> None:
        labels = tuple(labels)
        if not labels or labels[0] != TAU:
            raise CheckError(f"the label table of an LTS must start with {TAU!r}; got {labels!r}")
        if len(set(labels)) != len(labels):
            raise CheckError(f"the label table of an LTS has duplicate labels: {labels!r}")
        if not all(isinstance(name, str) for name in labels):
            raise CheckError(f"LTS labels must be strings; got {labels!r}")
        if not isinstance(n_states, int | np.integer) or n_states < 1:
            raise CheckError(f"an LTS needs at least one state; got n_states={n_states!r}")
        if not isinstance(initial, int | np.integer) or not 0 <= initial < n_states:
            raise CheckError(
                f"initial state {initial!r} is not a state of an LTS with {n_states} states "
                f"(expected 0..{n_states - 1})"
            )
        arrays = [np.asarray(a, dtype=np.int64).reshape(-1) for a in (src, label, dst)]
        if len({len(a) for a in arrays}) != 1:
            raise CheckError(
                "src, label and dst of an LTS must have the same length; got "
                + ", ".join(str(len(a)) for a in arrays)
            )
        s, lab, d = arrays
        for name, values, bound in (("src", s, n_states), ("dst", d, n_states)):
            if len(values) and (values.min() < 0 or values.max() >= bound):
                bad = int(values[(values < 0) | (values >= bound)][0])
                raise CheckError(
                    f"transition {name} {bad} is not a state of an LTS with {n_states} states"
                )
        if len(lab) and (lab.min() < 0 or lab.max() >= len(labels)):
            bad = int(lab[(lab < 0) | (lab >= len(labels))][0])
            raise CheckError(f"label index {bad} is not in the label table {labels!r}")
        # Sorting by (src, label, dst) and dropping repeats makes the transitions a set.
        key = np.unique(np.stack([s, lab, d], axis=1), axis=0) if len(s) else np.zeros((0, 3))
        object.__setattr__(self, "n_states", int(n_states))
        object.__setattr__(self, "initial", int(initial))
        object.__setattr__(self, "src", _frozen(key[:, 0]))
        object.__setattr__(self, "label", _frozen(key[:, 1]))
        object.__setattr__(self, "dst", _frozen(key[:, 2]))
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "complete", bool(complete))
        object.__setattr__(self, "reason", reason)

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError(f"LTS is frozen; cannot set {key!r}")

    def __delattr__(self, key: str) -> None:
        raise AttributeError(f"LTS is frozen; cannot delete {key!r}")

    @classmethod
    def from_transitions(
        cls,
        transitions: Iterable[tuple[int, str, int]],
        *,
        n_states: int | None = None,
        initial: int = 0,
    ) -> LTS:
        """An LTS from ``(src, label, dst)`` triples with label names.

        ``n_states`` defaults to one more than the largest state mentioned (at least 1);
        labels are numbered in order of first mention after :data:`TAU`.

        >>> LTS.from_transitions([(0, "a", 1), (0, "b", 2)]).n_states
        3
        """
        triples = list(transitions)
        table: dict[str, int] = {TAU: 0}
        src: list[int] = []
        lab: list[int] = []
        dst: list[int] = []
        for triple in triples:
            if len(triple) != 3:
                raise CheckError(f"an LTS transition is a (src, label, dst) triple; got {triple!r}")
            s, name, d = triple
            if not isinstance(name, str):
                raise CheckError(f"LTS labels must be strings; got {name!r} in {triple!r}")
            for state in (s, d):
                if not isinstance(state, int | np.integer) or state < 0:
                    raise CheckError(
                        f"LTS states are non-negative integers; got {state!r} in {triple!r}"
                    )
            src.append(int(s))
            lab.append(table.setdefault(name, len(table)))
            dst.append(int(d))
        if n_states is None:
            n_states = max([*src, *dst, initial, 0]) + 1
        return cls(n_states, initial, src, lab, dst, tuple(table))

    @property
    def n_transitions(self) -> int:
        """How many transitions there are."""
        return len(self.src)

    @property
    def visible_labels(self) -> tuple[str, ...]:
        """The labels other than :data:`TAU`, in table order."""
        return self.labels[1:]

    def transitions(self) -> Iterator[tuple[int, str, int]]:
        """The transitions as ``(src, label name, dst)``, sorted."""
        names = self.labels
        columns = (self.src.tolist(), self.label.tolist(), self.dst.tolist())
        for s, lab, d in zip(*columns, strict=True):
            yield s, names[lab], d

    def _key(self) -> tuple[object, ...]:
        # Equal LTSs may number their labels differently: compare label names.
        names = sorted(self.labels)
        rank = np.array([names.index(name) for name in self.labels], dtype=np.int64)
        rows = np.stack([self.src, rank[self.label], self.dst], axis=1)
        rows = rows[np.lexsort(rows.T[::-1])]
        return (self.n_states, self.initial, tuple(names), rows.tobytes(), self.complete)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LTS):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __repr__(self) -> str:
        if self.n_transitions <= _REPR_LIMIT and self.complete:
            return (
                f"LTS.from_transitions({list(self.transitions())!r}, "
                f"n_states={self.n_states}, initial={self.initial})"
            )
        return (
            f"LTS(states={self.n_states}, transitions={self.n_transitions}, "
            f"labels={len(self.labels)}, initial={self.initial}, complete={self.complete})"
        )


def lts_from_net(
    net: Net,
    observe: Mapping[str, str] | Callable[[str], str | None],
    *,
    max_states: int | None = None,
    timeout: float | None = None,
    max_memory: int | None = None,
    reduce: bool = False,
) -> LTS:
    """The LTS of ``net``'s reachability graph as seen through ``observe``.

    States are the reachable markings (state 0 is the initial marking), one transition per
    edge of the reachability graph.  ``observe`` maps a transition name to its label: a
    mapping (transitions it lacks are internal) or a callable (answering ``None`` for
    internal ones).  A label equal to :data:`TAU` is internal too.  The budgets are those of
    :func:`petriflow.check.reachability_graph`; when one stops the exploration, the LTS has
    ``complete=False`` and the explorer's reason.  ``reduce=True`` explores the
    :func:`~petriflow.check.reduced_graph` instead: a branching-bisimilar LTS of (often far)
    fewer states.

    >>> from petriflow.nets import Net
    >>> net = Net.from_arcs(pre={"go": ["p"], "back": ["q"]}, post={"go": ["q"], "back": ["p"]},
    ...                     initial={"p": 1})
    >>> lts = lts_from_net(net, {"go": "a"})
    >>> list(lts.transitions())
    [(0, 'a', 1), (1, 'tau', 0)]
    """
    names = [t.name for t in net.transitions]
    if callable(observe):
        chosen = [observe(name) for name in names]
    elif isinstance(observe, Mapping):
        unknown = sorted(set(observe) - set(names))
        if unknown:
            raise CheckError(
                f"observation names transitions {unknown!r} that net {net.name!r} does not "
                f"have; its transitions are: {', '.join(names)}"
            )
        chosen = [observe.get(name) for name in names]
    else:
        raise CheckError(
            f"observe must be a mapping or a callable from transition names to labels; "
            f"got {type(observe).__name__}"
        )
    table: dict[str, int] = {TAU: 0}
    codes = np.zeros(len(names), dtype=np.int64)
    for t, label in enumerate(chosen):
        if label is None:
            continue
        if not isinstance(label, str):
            raise CheckError(
                f"observation of transition {names[t]!r} must be a label string or None; "
                f"got {label!r}"
            )
        codes[t] = table.setdefault(label, len(table))
    if reduce:
        graph = reduced_graph(net, np.flatnonzero(codes == 0).tolist(), max_states=max_states,
                              timeout=timeout, max_memory=max_memory)
    else:
        graph = reachability_graph(
            net, max_states=max_states, timeout=timeout, max_memory=max_memory
        )
    transition = np.asarray(graph.transitions, dtype=np.int64)
    return LTS(
        len(graph),
        graph.initial,
        graph.sources,
        codes[transition],
        graph.targets,
        tuple(table),
        complete=graph.complete,
        reason=graph.space.reason,
    )


def tau_reduce(lts: LTS) -> LTS:
    """``lts`` without its inert internal steps: branching bisimilar, usually much smaller.

    Keeps the states reachable from the initial one, merges every strongly connected
    component of :data:`TAU` steps into one state, and then merges the two ends of every
    :data:`TAU` step that is *inert* (its source and target are branching bisimilar).  A
    :data:`TAU` step that discards an option (``tau.a + b``) is not inert and stays, so the
    branching structure is kept.  States are renumbered in breadth-first order from the
    initial state, which becomes state 0.

    >>> lts = LTS.from_transitions([(0, TAU, 1), (1, TAU, 0), (1, "a", 2), (2, TAU, 3),
    ...                             (3, "b", 4)])
    >>> list(tau_reduce(lts).transitions())
    [(0, 'a', 1), (1, 'b', 2)]
    """
    n, initial, src, lab, dst = _bisim.bfs_renumber(
        lts.n_states, lts.initial, lts.src, lts.label, lts.dst
    )
    sccs = _bisim.tau_sccs(n, src, lab, dst)
    n, initial, src, lab, dst = _bisim.quotient(sccs, initial, src, lab, dst)
    partition = _bisim.refine(n, src, lab, dst, branching=True, n_labels=len(lts.labels))
    groups = _bisim.inert_components(n, src, lab, dst, partition.block)
    n, initial, src, lab, dst = _bisim.quotient(groups, initial, src, lab, dst)
    n, initial, src, lab, dst = _bisim.bfs_renumber(n, initial, src, lab, dst)
    return LTS(n, initial, src, lab, dst, lts.labels, complete=lts.complete, reason=lts.reason)
