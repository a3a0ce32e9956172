"""The Petri net value type: places, transitions, arcs, and the builder that validates them.

A net is ``(P, T, pre, post, read, m0)`` (SEMANTICS.md section 1).  Read arcs are first
class: a transition with a read arc on ``p`` needs ``weight`` tokens on ``p`` and leaves them
there.  A place may carry both a consuming and a read arc of one transition; the transition
then needs the larger of the two weights and takes the consumed weight.

A :class:`Net` is frozen: it is made once (by :class:`NetBuilder` or :meth:`Net.from_arcs`),
and the index arrays and bitmasks every algorithm needs are computed in the constructor.
"""

from __future__ import annotations

import difflib
import numbers
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from petriflow.errors import NetError

__all__ = ["Arc", "Marking", "Net", "NetBuilder", "Place", "Transition"]

ArcKind = Literal["consume", "produce", "read"]
#: An arc list: per transition, ``(place index, weight)`` pairs sorted by place index.
ArcTable = tuple[tuple[tuple[int, int], ...], ...]


def _describe(fields: Sequence[tuple[str, object]]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in fields if v is not None)


@dataclass(frozen=True, slots=True, repr=False)
class Place:
    """A place: a stable ``name``, its ``role`` and the graph ``element`` it comes from.

    ``logical`` names the logical place a colour variant belongs to (``c/buf`` for
    ``c/buf[⊥]``) and ``colour`` the variant's colour; both are ``None`` for plain places.
    ``arg`` is the argument the compiler put in brackets after the role (the state of an
    FSM's ``k/state[s]``, the handler run of a contract's ``k.e/due[h]``), else ``None``.
    """

    name: str
    role: str | None = None
    element: str | None = None
    logical: str | None = None
    colour: str | None = None
    arg: str | None = None

    def __repr__(self) -> str:
        fields = [("role", self.role), ("element", self.element)]
        fields += [("logical", self.logical), ("colour", self.colour), ("arg", self.arg)]
        extra = _describe(fields)
        return f"Place({self.name!r}{', ' + extra if extra else ''})"


@dataclass(frozen=True, slots=True, repr=False)
class Transition:
    """A transition: a stable ``name``, its ``role`` and the graph ``element`` it comes from.

    ``logical`` names the logical transition a colour binding variant belongs to and
    ``colour`` the binding; both are ``None`` for plain transitions.  ``arg`` is the
    argument the compiler put in brackets after the role (the connection a slot's
    ``k.s/fire[c]`` serves, the handler run of an event's ``k.e/fire[h]``, an FSM
    transition), else ``None``.
    """

    name: str
    role: str | None = None
    element: str | None = None
    logical: str | None = None
    colour: str | None = None
    arg: str | None = None

    def __repr__(self) -> str:
        fields = [("role", self.role), ("element", self.element)]
        fields += [("logical", self.logical), ("colour", self.colour), ("arg", self.arg)]
        extra = _describe(fields)
        return f"Transition({self.name!r}{', ' + extra if extra else ''})"


@dataclass(frozen=True, slots=True)
class Arc:
    """An arc as the exporters and renderers see it: ``source -> target`` by name."""

    source: str
    target: str
    weight: int
    kind: ArcKind


class Marking(tuple[int, ...]):
    """A marking: the token count of every place, in the net's place order.

    Markings are immutable and hashable, so they can key dictionaries and fill sets.
    Use :meth:`Net.marking` to build one from place names and :meth:`Net.describe_marking`
    to read one back.

    >>> Marking((1, 0, 2))
    Marking((1, 0, 2))
    >>> Marking((1, 0, 2)).support()
    (0, 2)
    """

    __slots__ = ()

    def __new__(cls, counts: Iterable[int] = ()) -> Marking:
        values = tuple(counts)
        exact = True  # plain ints (the common case) are kept as they are
        for n in values:
            if type(n) is int and n >= 0:
                continue
            if not _is_count(n):
                raise NetError(f"a marking holds token counts (ints >= 0), not {n!r}")
            exact = False
        return super().__new__(cls, values if exact else (int(n) for n in values))

    def __repr__(self) -> str:
        return f"Marking({tuple(self)!r})"

    def support(self) -> tuple[int, ...]:
        """The indices of the places that hold at least one token."""
        return tuple(i for i, n in enumerate(self) if n)

    def is_safe(self) -> bool:
        """Whether no place holds more than one token."""
        return all(n <= 1 for n in self)


TransitionRef = Transition | str | int
PlaceRef = Place | str | int


def _is_count(n: object) -> bool:
    return isinstance(n, numbers.Integral) and not isinstance(n, bool) and int(n) >= 0


def check_counts(net_name: str, places: Sequence[Place], counts: Sequence[object]) -> None:
    """Refuse a marking that is not one int ``>= 0`` per place of the net."""
    if len(counts) != len(places):
        raise NetError(f"a marking of net {net_name!r} has {len(places)} counts, "
                       f"not {len(counts)}")
    for place, n in zip(places, counts, strict=True):
        if not _is_count(n):
            raise NetError(f"place {place.name!r} cannot hold {n!r} tokens; counts are "
                           f"ints >= 0", element=place.name)


def _index(ref: object, size: int) -> int | None:
    if isinstance(ref, numbers.Integral) and not isinstance(ref, bool) and 0 <= int(ref) < size:
        return int(ref)
    return None


def _arc_table(table: Sequence[Sequence[tuple[int, int]]]) -> ArcTable:
    if isinstance(table, tuple) and all(isinstance(arcs, tuple) for arcs in table):
        return table  # already a value: share it (with_initial keeps the arc tables)
    return tuple(tuple((int(p), int(w)) for p, w in arcs) for arcs in table)


def _frozen(array: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
    array.setflags(write=False)
    return array


def _unknown(kind: str, name: object, known: Sequence[str]) -> NetError:
    close = difflib.get_close_matches(str(name), known, n=3)
    hint = f"; did you mean: {', '.join(close)}?" if close else ""
    return NetError(f"the net has no {kind} {name!r}{hint}", element=str(name))


def _lookup(kind: str, ref: object, names: Mapping[str, int]) -> int:
    """The index of the ``kind`` (place or transition) named or numbered ``ref``."""
    if isinstance(ref, str):
        try:
            return names[ref]
        except KeyError:
            raise _unknown(kind, ref, list(names)) from None
    index = _index(ref, len(names))
    if index is not None:
        return index
    raise NetError(f"{kind} {ref!r} is neither a name nor an index in 0..{len(names) - 1}")


class Net:
    """A frozen place/transition net with read arcs and arc weights.

    Build one with :class:`NetBuilder` or :meth:`Net.from_arcs`; nothing mutates it after.

    >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 1})
    >>> net
    Net('net', places=2, transitions=1, arcs=2)
    >>> net.describe_marking(net.initial)
    {'p': 1}
    """

    __slots__ = (
        "_hash",
        "_key",
        "_matrices",
        "consumers",
        "initial",
        "is_ordinary",
        "name",
        "need_bits",
        "place_index",
        "places",
        "post",
        "post_bits",
        "pre",
        "pre_bits",
        "producers",
        "read",
        "read_bits",
        "readers",
        "transition_index",
        "transitions",
    )

    name: str
    places: tuple[Place, ...]
    transitions: tuple[Transition, ...]
    #: Per transition, the consumed ``(place index, weight)`` pairs.
    pre: ArcTable
    #: Per transition, the produced ``(place index, weight)`` pairs.
    post: ArcTable
    #: Per transition, the read ``(place index, weight)`` pairs.
    read: ArcTable
    initial: Marking
    place_index: Mapping[str, int]
    transition_index: Mapping[str, int]
    #: Per transition, bitmasks over place indices (bit ``i`` is place ``i``).
    pre_bits: tuple[int, ...]
    post_bits: tuple[int, ...]
    read_bits: tuple[int, ...]
    need_bits: tuple[int, ...]
    #: Per place, the transitions that consume from, produce into, and read it.
    consumers: tuple[tuple[int, ...], ...]
    producers: tuple[tuple[int, ...], ...]
    readers: tuple[tuple[int, ...], ...]
    #: Every arc weight is 1.
    is_ordinary: bool
    _key: tuple[object, ...]
    _hash: int
    _matrices: dict[str, npt.NDArray[np.int64]]

    def __init__(
        self,
        name: str,
        places: Sequence[Place],
        transitions: Sequence[Transition],
        pre: ArcTable,
        post: ArcTable,
        read: ArcTable,
        initial: Sequence[int],
    ) -> None:
        places = tuple(places)
        transitions = tuple(transitions)
        pre, post, read = (_arc_table(table) for table in (pre, post, read))
        n_p, n_t = len(places), len(transitions)
        place_index = {p.name: i for i, p in enumerate(places)}
        transition_index = {t.name: i for i, t in enumerate(transitions)}
        for kind, names in (("places", [p.name for p in places]),
                            ("transitions", [t.name for t in transitions])):
            if len(set(names)) != len(names):
                dup = next(x for x in names if names.count(x) > 1)
                raise NetError(f"net {name!r} has two {kind} named {dup!r}; names must be "
                               f"unique", element=dup)
        if not (len(pre) == len(post) == len(read) == n_t):
            raise AssertionError("arc tables must have one entry per transition")
        check_counts(name, places, initial)

        def bits(table: ArcTable) -> tuple[int, ...]:
            return tuple(sum(1 << p for p, _ in arcs) for arcs in table)

        def users(table: ArcTable) -> tuple[tuple[int, ...], ...]:
            per_place: list[list[int]] = [[] for _ in range(n_p)]
            for t, arcs in enumerate(table):
                for p, _ in arcs:
                    per_place[p].append(t)
            return tuple(tuple(ts) for ts in per_place)

        set_ = object.__setattr__
        set_(self, "name", name)
        set_(self, "places", places)
        set_(self, "transitions", transitions)
        set_(self, "pre", pre)
        set_(self, "post", post)
        set_(self, "read", read)
        set_(self, "initial", Marking(int(n) for n in initial))
        set_(self, "place_index", place_index)
        set_(self, "transition_index", transition_index)
        set_(self, "_matrices", {})
        set_(self, "pre_bits", bits(pre))
        set_(self, "post_bits", bits(post))
        set_(self, "read_bits", bits(read))
        need_bits = tuple(a | b for a, b in zip(self.pre_bits, self.read_bits, strict=True))
        set_(self, "need_bits", need_bits)
        set_(self, "consumers", users(pre))
        set_(self, "producers", users(post))
        set_(self, "readers", users(read))
        set_(self, "is_ordinary", all(w == 1 for table in (pre, post, read)
                                      for arcs in table for _, w in arcs))
        set_(self, "_key", (name, places, transitions, pre, post, read, self.initial))
        set_(self, "_hash", hash(self._key))

    # -- dense matrices: made on first use, since a large compiled net would need
    # gigabytes for them and the bitset algorithms never look at them --------------------

    def _matrix(self, key: str) -> npt.NDArray[np.int64]:
        cached = self._matrices.get(key)
        if cached is not None:
            return cached
        shape = (len(self.transitions), len(self.places))
        if key == "need":
            m = np.maximum(self.pre_matrix, self.read_matrix)
        elif key == "incidence":
            m = (self.post_matrix - self.pre_matrix).T.copy()
        else:
            m = np.zeros(shape, dtype=np.int64)
            table = {"pre": self.pre, "post": self.post, "read": self.read}[key]
            for t, arcs in enumerate(table):
                for p, w in arcs:
                    m[t, p] = w
        self._matrices[key] = _frozen(m)
        return m

    @property
    def pre_matrix(self) -> npt.NDArray[np.int64]:
        """``(T, P)`` weights of the consuming arcs (read-only)."""
        return self._matrix("pre")

    @property
    def post_matrix(self) -> npt.NDArray[np.int64]:
        """``(T, P)`` weights of the producing arcs (read-only)."""
        return self._matrix("post")

    @property
    def read_matrix(self) -> npt.NDArray[np.int64]:
        """``(T, P)`` weights of the read arcs (read-only)."""
        return self._matrix("read")

    @property
    def need_matrix(self) -> npt.NDArray[np.int64]:
        """``(T, P)`` tokens each transition needs to be enabled: ``max(pre, read)``."""
        return self._matrix("need")

    @property
    def incidence(self) -> npt.NDArray[np.int64]:
        """``(P, T)`` incidence matrix ``post - pre`` (read arcs leave no trace in it)."""
        return self._matrix("incidence")

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError(f"Net is frozen; cannot set {key!r}")

    def __delattr__(self, key: str) -> None:
        raise AttributeError(f"Net is frozen; cannot delete {key!r}")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Net):
            return NotImplemented
        return bool(self._key == other._key)

    def __hash__(self) -> int:
        return self._hash

    def __repr__(self) -> str:
        n_arcs = sum(len(a) for table in (self.pre, self.post, self.read) for a in table)
        return (
            f"Net({self.name!r}, places={len(self.places)}, "
            f"transitions={len(self.transitions)}, arcs={n_arcs})"
        )

    def _repr_mimebundle_(self, include: object = None, exclude: object = None) -> dict[str, str]:
        """A notebook shows the drawing in the initial marking
        (:func:`petriflow.nets.render.render`), or the sizes when Graphviz's ``dot`` is
        absent."""
        from petriflow._display import net_bundle

        return net_bundle(self)

    def _repr_svg_(self) -> str | None:
        """The drawing as SVG text (``None`` without Graphviz's ``dot``)."""
        return self._repr_mimebundle_().get("image/svg+xml")

    def __reduce__(self) -> tuple[object, ...]:
        return (Net, self._key)

    # -- construction ------------------------------------------------------------------

    @classmethod
    def from_arcs(
        cls,
        *,
        pre: Mapping[str, Mapping[str, int] | Iterable[str]] | None = None,
        post: Mapping[str, Mapping[str, int] | Iterable[str]] | None = None,
        read: Mapping[str, Mapping[str, int] | Iterable[str]] | None = None,
        initial: Mapping[str, int] | None = None,
        places: Iterable[str] = (),
        transitions: Iterable[str] = (),
        name: str = "net",
    ) -> Net:
        """A net from arc dictionaries keyed by transition name, for tests and quick models.

        Places and transitions are created in order of first mention (``places`` and
        ``transitions`` add ones no arc mentions).  Arc values are either place names (weight
        1) or ``{place: weight}``.

        >>> net = Net.from_arcs(pre={"t": {"p": 2}}, post={"t": ["q"]}, initial={"p": 2})
        >>> [p.name for p in net.places], net.is_ordinary
        (['p', 'q'], False)
        """
        tables = {"consume": pre or {}, "produce": post or {}, "read": read or {}}
        place_names: dict[str, None] = dict.fromkeys(places)
        transition_names: dict[str, None] = dict.fromkeys(transitions)
        arcs: list[tuple[ArcKind, str, str, int]] = []
        kind: ArcKind
        for kind in ("consume", "produce", "read"):
            for t, spec in tables[kind].items():
                transition_names.setdefault(t)
                names = [spec] if isinstance(spec, str) else spec
                weights = spec if isinstance(spec, Mapping) else dict.fromkeys(names, 1)
                for p, w in weights.items():
                    place_names.setdefault(p)
                    arcs.append((kind, p, t, w))
        for p in initial or {}:
            place_names.setdefault(p)
        builder = NetBuilder(name)
        for p in place_names:
            builder.place(p, tokens=(initial or {}).get(p, 0))
        for t in transition_names:
            builder.transition(t)
        for kind, p, t, w in arcs:
            if kind == "consume":
                builder.arc(p, t, w)
            elif kind == "produce":
                builder.arc(t, p, w)
            else:
                builder.read_arc(p, t, w)
        return builder.build()

    def with_initial(self, marking: Mapping[str, int] | Sequence[int]) -> Net:
        """The same net with another initial marking (a new value; this one is unchanged)."""
        if isinstance(marking, Mapping):
            m = self.marking(marking)
        else:
            check_counts(self.name, self.places, marking)
            m = Marking(marking)
        return Net(self.name, self.places, self.transitions, self.pre, self.post, self.read, m)

    # -- lookup ------------------------------------------------------------------------

    def place_id(self, ref: PlaceRef) -> int:
        """The index of a place given as a :class:`Place`, a name or an index."""
        return _lookup("place", ref.name if isinstance(ref, Place) else ref, self.place_index)

    def transition_id(self, ref: TransitionRef) -> int:
        """The index of a transition given as a :class:`Transition`, a name or an index."""
        return _lookup("transition", ref.name if isinstance(ref, Transition) else ref,
                       self.transition_index)

    def place(self, ref: PlaceRef) -> Place:
        """The :class:`Place` given by name or index."""
        return self.places[self.place_id(ref)]

    def transition(self, ref: TransitionRef) -> Transition:
        """The :class:`Transition` given by name or index."""
        return self.transitions[self.transition_id(ref)]

    def arcs(self) -> Iterator[Arc]:
        """Every arc, transition by transition: consumed, produced, then read arcs."""
        for t, tr in enumerate(self.transitions):
            for p, w in self.pre[t]:
                yield Arc(self.places[p].name, tr.name, w, "consume")
            for p, w in self.post[t]:
                yield Arc(tr.name, self.places[p].name, w, "produce")
            for p, w in self.read[t]:
                yield Arc(self.places[p].name, tr.name, w, "read")

    # -- markings ----------------------------------------------------------------------

    def marking(self, tokens: Mapping[str, int] | Iterable[str] = ()) -> Marking:
        """A marking from place names: ``{name: count}``, or names that hold one token each.

        >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]})
        >>> net.marking({"q": 1})
        Marking((0, 1))
        """
        counts = [0] * len(self.places)
        if isinstance(tokens, str):
            tokens = [tokens]
        items = tokens.items() if isinstance(tokens, Mapping) else ((p, 1) for p in tokens)
        for p, n in items:
            if not _is_count(n):
                raise NetError(f"place {p!r} cannot hold {n!r} tokens; counts are ints >= 0",
                               element=str(p))
            counts[self.place_id(p)] = n
        return Marking(counts)

    def describe_marking(self, marking: Sequence[int]) -> dict[str, int]:
        """``{place name: count}`` for the places that hold tokens."""
        return {self.places[i].name: int(n) for i, n in enumerate(marking) if n}


class NetBuilder:
    """Builds a :class:`Net` step by step, refusing each mistake when it is made.

    Places and transitions share one name space (as PNML ids do).  An arc from a place to
    a transition consumes, one from a transition to a place produces; :meth:`read_arc`
    adds a read (test) arc.  A refused call leaves the builder as it was.

    >>> b = NetBuilder("toggle")
    >>> b.place("off", tokens=1); b.place("on"); b.transition("switch")
    'off'
    'on'
    'switch'
    >>> b.arc("off", "switch"); b.arc("switch", "on")
    >>> b.build()
    Net('toggle', places=2, transitions=1, arcs=2)
    >>> b.arc("off", "nowhere")
    Traceback (most recent call last):
    ...
    petriflow.errors.NetError: arc 'off' -> 'nowhere': net 'toggle' has no place or \
transition 'nowhere'
    """

    def __init__(self, name: str = "net") -> None:
        self.name = name
        self._places: dict[str, Place] = {}
        self._tokens: dict[str, int] = {}
        self._transitions: dict[str, Transition] = {}
        self._arcs: dict[tuple[str, str, ArcKind], int] = {}

    def _check_new(self, name: object) -> str:
        if not isinstance(name, str) or not name:
            raise NetError(f"names of places and transitions must be non-empty strings, "
                           f"not {name!r}", element=repr(name))
        if name in self._places or name in self._transitions:
            kind = "place" if name in self._places else "transition"
            raise NetError(f"net {self.name!r} already has a {kind} named {name!r}; "
                           f"names must be unique", element=name)
        return name

    def place(
        self,
        name: str,
        *,
        tokens: int = 0,
        role: str | None = None,
        element: str | None = None,
        logical: str | None = None,
        colour: str | None = None,
        arg: str | None = None,
    ) -> str:
        """Add a place holding ``tokens`` initially; returns its name."""
        self._check_new(name)
        if not isinstance(tokens, int) or isinstance(tokens, bool) or tokens < 0:
            raise NetError(f"place {name!r} cannot hold {tokens!r} tokens initially; "
                           f"counts are ints >= 0", element=name)
        self._places[name] = Place(name, role, element, logical, colour, arg)
        self._tokens[name] = tokens
        return name

    def transition(
        self,
        name: str,
        *,
        role: str | None = None,
        element: str | None = None,
        logical: str | None = None,
        colour: str | None = None,
        arg: str | None = None,
    ) -> str:
        """Add a transition; returns its name."""
        self._check_new(name)
        self._transitions[name] = Transition(name, role, element, logical, colour, arg)
        return name

    def _check_weight(self, source: str, target: str, weight: object) -> int:
        if not isinstance(weight, int) or isinstance(weight, bool) or weight < 1:
            raise NetError(f"arc {source!r} -> {target!r} has weight {weight!r}; "
                           f"weights are ints >= 1", element=f"{source}->{target}")
        return weight

    def _known(self, source: str, target: str, name: str) -> None:
        if name not in self._places and name not in self._transitions:
            known = list(self._places) + list(self._transitions)
            close = difflib.get_close_matches(str(name), known, n=3)
            hint = f"; did you mean: {', '.join(close)}?" if close else ""
            raise NetError(f"arc {source!r} -> {target!r}: net {self.name!r} has no place or "
                           f"transition {name!r}{hint}", element=str(name))

    def _add(self, key: tuple[str, str, ArcKind], weight: int) -> None:
        if key in self._arcs:
            place, transition, kind = key
            source, target = (transition, place) if kind == "produce" else (place, transition)
            raise NetError(f"net {self.name!r} already has a {kind} arc {source!r} -> "
                           f"{target!r}; give one arc its total weight instead",
                           element=f"{source}->{target}")
        self._arcs[key] = weight

    def arc(self, source: str, target: str, weight: int = 1) -> None:
        """Add a consuming (place -> transition) or producing (transition -> place) arc."""
        self._known(source, target, source)
        self._known(source, target, target)
        self._check_weight(source, target, weight)
        if source in self._places and target in self._transitions:
            self._add((source, target, "consume"), weight)
        elif source in self._transitions and target in self._places:
            self._add((target, source, "produce"), weight)
        else:
            kind = "place" if source in self._places else "transition"
            raise NetError(f"arc {source!r} -> {target!r} joins two {kind}s; arcs join a place "
                           f"and a transition", element=f"{source}->{target}")

    def read_arc(self, place: str, transition: str, weight: int = 1) -> None:
        """Add a read arc: ``transition`` needs ``weight`` tokens on ``place`` and keeps them."""
        self._known(place, transition, place)
        self._known(place, transition, transition)
        self._check_weight(place, transition, weight)
        if place not in self._places or transition not in self._transitions:
            raise NetError(f"read arc {place!r} -> {transition!r} must go from a place to a "
                           f"transition", element=f"{place}->{transition}")
        self._add((place, transition, "read"), weight)

    def build(self) -> Net:
        """The frozen net; the builder can go on and build more."""
        p_index = {name: i for i, name in enumerate(self._places)}
        t_index = {name: i for i, name in enumerate(self._transitions)}
        tables: dict[ArcKind, list[list[tuple[int, int]]]] = {
            kind: [[] for _ in t_index] for kind in ("consume", "produce", "read")
        }
        for (p, t, kind), w in self._arcs.items():
            tables[kind][t_index[t]].append((p_index[p], w))

        def table(kind: ArcKind) -> ArcTable:
            return tuple(tuple(sorted(arcs)) for arcs in tables[kind])

        return Net(
            self.name,
            list(self._places.values()),
            list(self._transitions.values()),
            table("consume"),
            table("produce"),
            table("read"),
            [self._tokens[p] for p in self._places],
        )
