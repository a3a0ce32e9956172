"""Re-firing long transition sequences fast, with the semantics of :func:`~petriflow.nets.fire`.

A run record of an hour holds hundreds of millions of firings; checking each with
:func:`~petriflow.nets.fire` (which validates the marking and builds a new one per step)
re-fires about 40k a second.  :func:`fire_prefix` plays the same token game on a Python int
bitset while the marking stays 1-safe (every compiled net, always) and on a list of counts
otherwise, and it stops at the first transition the marking does not enable instead of
raising: the caller then calls :func:`~petriflow.nets.fire` on that marking and transition,
which raises exactly the error a firing-by-firing replay would have raised.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence

from petriflow.nets._firing import _check_marking
from petriflow.nets._net import Marking, Net

__all__ = ["fire_prefix"]


def fire_prefix(net: Net, marking: Sequence[int],
                transitions: Iterable[int]) -> tuple[Marking, int]:
    """Fire transition indices in order from ``marking`` while each is enabled.

    Returns the marking reached and how many fired: all of ``transitions`` when they are a
    firing sequence of ``net`` from ``marking``; otherwise the transition after the returned
    count is not enabled in the returned marking (or is no index of ``net``), and
    ``fire(net, marking, t)`` raises the :class:`~petriflow.errors.FiringError` a replay by
    :func:`~petriflow.nets.fire` gives there.  Each step is :func:`~petriflow.nets.fire`'s:
    enabled when every input and read place holds its arc's weight, then the inputs' weights
    are taken and the outputs' added.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"],
    ...                     "back": ["a"]}, initial={"a": 1})
    >>> go, back = net.transition_id("go"), net.transition_id("back")
    >>> marking, fired = fire_prefix(net, net.initial, [go, back, go])
    >>> net.describe_marking(marking), fired
    ({'b': 1}, 3)
    >>> marking, fired = fire_prefix(net, net.initial, [go, go, back])
    >>> net.describe_marking(marking), fired
    ({'b': 1}, 1)
    """
    _check_marking(net, marking)
    counts = list(marking)
    steps: Iterator[int] = iter(transitions)
    fired = 0
    if net.is_ordinary and all(n <= 1 for n in counts):
        bits, fired, clashed = _fire_bits(net, counts, steps)
        counts = [(bits >> p) & 1 for p in range(len(counts))]
        if clashed is None:
            return Marking(counts), fired
        # a place would get a second token: go on with counts from that very step
        steps = _chain(clashed, steps)
    more = _fire_counts(net, counts, steps)
    return Marking(counts), fired + more


def _chain(first: int, rest: Iterable[int]) -> Iterator[int]:
    yield first
    yield from rest


def _fire_bits(net: Net, counts: list[int],
               steps: Iterable[int]) -> tuple[int, int, int | None]:
    """Fire while enabled and 1-safe: the bitset reached, the count fired, and the
    transition that would have put a second token on a place (``None`` when none did)."""
    need, pre, post = net.need_bits, net.pre_bits, net.post_bits
    n = len(need)
    bits = sum(1 << p for p, c in enumerate(counts) if c)
    fired = 0
    for t in steps:
        if not 0 <= t < n:
            break
        want = need[t]
        if bits & want != want:
            break
        kept = bits & ~pre[t]
        out = post[t]
        if kept & out:
            return bits, fired, t
        bits = kept | out
        fired += 1
    return bits, fired, None


def _fire_counts(net: Net, counts: list[int], steps: Iterable[int]) -> int:
    """Fire while enabled, changing ``counts`` in place: how many fired."""
    needs = [tuple(net.pre[t]) + tuple(net.read[t]) for t in range(len(net.transitions))]
    pre, post = net.pre, net.post
    n = len(needs)
    fired = 0
    for t in steps:
        if not 0 <= t < n or any(counts[p] < w for p, w in needs[t]):
            break
        for p, w in pre[t]:
            counts[p] -= w
        for p, w in post[t]:
            counts[p] += w
        fired += 1
    return fired
