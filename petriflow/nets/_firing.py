"""The token game: enabling, firing, the incidence matrix, and bitset markings.

Two representations of a marking serve two purposes.  :class:`~petriflow.nets.Marking` is
the general one (a token count per place, for any P/T net).  A *bitset* is a Python int with
bit ``i`` set when place ``i`` holds a token; it represents markings of 1-safe ordinary nets
(every compiled net) and is the model checker's fast path.  Both agree on every step; the
functions here are the reference the faster checker code is tested against.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import numpy.typing as npt

from petriflow.errors import FiringError, NetError
from petriflow.nets._net import Marking, Net, Transition, TransitionRef, check_counts

__all__ = [
    "enabled",
    "enabled_bits",
    "fire",
    "fire_bits",
    "fire_sequence",
    "from_bits",
    "incidence_matrix",
    "is_enabled",
    "to_bits",
]


def _check_marking(net: Net, marking: Sequence[int]) -> None:
    if isinstance(marking, Marking):  # its counts were checked when it was made
        if len(marking) != len(net.places):
            check_counts(net.name, net.places, marking)
    else:
        check_counts(net.name, net.places, marking)


def _missing_place(net: Net, marking: Sequence[int], t: int) -> int | None:
    for arcs in (net.pre[t], net.read[t]):
        for p, w in arcs:
            if marking[p] < w:
                return p
    return None


def is_enabled(net: Net, marking: Sequence[int], transition: TransitionRef) -> bool:
    """Whether ``transition`` may fire in ``marking``.

    >>> net = Net.from_arcs(pre={"t": ["p"]}, read={"t": ["r"]}, initial={"p": 1})
    >>> is_enabled(net, net.initial, "t")
    False
    """
    _check_marking(net, marking)
    return _missing_place(net, marking, net.transition_id(transition)) is None


def enabled(net: Net, marking: Sequence[int]) -> tuple[Transition, ...]:
    """The transitions ``marking`` enables, in the net's transition order.

    >>> net = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, initial={"p": 1})
    >>> enabled(net, net.initial)
    (Transition('a'),)
    """
    _check_marking(net, marking)
    return tuple(
        net.transitions[t]
        for t in range(len(net.transitions))
        if _missing_place(net, marking, t) is None
    )


def fire(net: Net, marking: Sequence[int], transition: TransitionRef) -> Marking:
    """The marking after ``transition`` fires in ``marking``.

    Raises :class:`~petriflow.errors.FiringError` naming the first input place that lacks
    tokens when ``marking`` does not enable ``transition``.

    >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": {"q": 2}}, initial={"p": 1})
    >>> net.describe_marking(fire(net, net.initial, "t"))
    {'q': 2}
    >>> fire(net, net.marking(), "t")
    Traceback (most recent call last):
    ...
    petriflow.errors.FiringError: transition 't' is not enabled: place 'p' holds 0 tokens, \
it needs 1
    """
    _check_marking(net, marking)
    counts = list(marking)
    _fire_into(net, counts, net.transition_id(transition))
    return Marking(counts)


def _fire_into(net: Net, counts: list[int], t: int) -> None:
    """Fire transition ``t`` on ``counts`` in place (the error of :func:`fire`)."""
    missing = _missing_place(net, counts, t)
    if missing is not None:
        need = max(w for arcs in (net.pre[t], net.read[t]) for p, w in arcs if p == missing)
        name, place = net.transitions[t].name, net.places[missing].name
        raise FiringError(
            f"transition {name!r} is not enabled: place {place!r} holds "
            f"{counts[missing]} tokens, it needs {need}",
            transition=name,
            place=place,
        )
    for p, w in net.pre[t]:
        counts[p] -= w
    for p, w in net.post[t]:
        counts[p] += w


def fire_sequence(
    net: Net, sequence: Iterable[TransitionRef], marking: Sequence[int] | None = None
) -> Marking:
    """The marking after firing ``sequence`` from ``marking`` (default: the initial one).

    The counts are checked once and fired in place: a witness hundreds of steps long on
    a net of hundreds of places is confirmed in milliseconds, not one checked
    :class:`Marking` a step."""
    start = Marking(net.initial if marking is None else marking)
    _check_marking(net, start)
    counts = list(start)
    for t in sequence:
        _fire_into(net, counts, net.transition_id(t))
    return Marking(counts)


def incidence_matrix(net: Net) -> npt.NDArray[np.int64]:
    """The ``(places, transitions)`` incidence matrix ``C = post - pre`` (read-only).

    After firing a sequence with count vector ``x`` from ``m0``, the marking is
    ``m0 + C @ x``.

    >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]})
    >>> incidence_matrix(net).tolist()
    [[-1], [1]]
    """
    return net.incidence


def _require_bitset_net(net: Net) -> None:
    if not net.is_ordinary:
        raise NetError(f"net {net.name!r} has arc weights above 1; bitset markings need an "
                       f"ordinary 1-safe net, use Marking instead")


def to_bits(net: Net, marking: Sequence[int]) -> int:
    """The bitset of a 1-safe marking (bit ``i`` set when place ``i`` holds a token).

    >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"q": 1})
    >>> to_bits(net, net.initial)
    2
    """
    _check_marking(net, marking)
    bits = 0
    for i, n in enumerate(marking):
        if n > 1:
            raise NetError(f"place {net.places[i].name!r} holds {n} tokens; a bitset marking "
                           f"holds at most one per place", element=net.places[i].name)
        if n:
            bits |= 1 << i
    return bits


def from_bits(net: Net, bits: int) -> Marking:
    """The :class:`Marking` of a bitset."""
    if bits < 0 or bits >> len(net.places):
        raise NetError(f"bitset {bits:#x} sets bits beyond the {len(net.places)} places of "
                       f"net {net.name!r}")
    return Marking((bits >> i) & 1 for i in range(len(net.places)))


def enabled_bits(net: Net, bits: int) -> tuple[int, ...]:
    """The indices of the transitions a bitset marking enables."""
    _require_bitset_net(net)
    need = net.need_bits
    return tuple(t for t in range(len(need)) if bits & need[t] == need[t])


def fire_bits(net: Net, bits: int, transition: TransitionRef) -> int:
    """The bitset after firing ``transition``; refuses steps that leave the 1-safe world.

    Raises :class:`~petriflow.errors.FiringError` when the transition is not enabled and
    :class:`~petriflow.errors.NetError` when firing would put a second token on a place
    (the checker reports that as a safety violation; here it is outside the representation).
    """
    _require_bitset_net(net)
    t = net.transition_id(transition)
    need = net.need_bits[t]
    if bits & need != need:
        return to_bits(net, fire(net, from_bits(net, bits), t))  # raises the FiringError
    kept = bits & ~net.pre_bits[t]
    clash = kept & net.post_bits[t]
    if clash:
        p = net.places[clash.bit_length() - 1].name
        raise NetError(f"firing {net.transitions[t].name!r} puts a second token on place "
                       f"{p!r}; the marking leaves the 1-safe bitset representation", element=p)
    return kept | net.post_bits[t]
