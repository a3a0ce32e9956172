"""Small net helpers for the compiler's tests: arcs by name, firing by name, the oracle's BFS."""

from __future__ import annotations

from petriflow.nets import Marking, Net, enabled, fire
from tests.oracle import breadth_first, dead


def arcs(net: Net, transition: str) -> tuple[set[str], set[str], set[str]]:
    """``(consumed, produced, read)`` place names of ``transition``."""
    t = net.transition_id(transition)

    def names(table: tuple[tuple[tuple[int, int], ...], ...]) -> set[str]:
        return {net.places[p].name for p, _ in table[t]}

    return names(net.pre), names(net.post), names(net.read)


def marked(net: Net, marking: Marking) -> set[str]:
    """The names of the marked places."""
    return set(net.describe_marking(marking))


def run(net: Net, *transitions: str, start: Marking | None = None) -> Marking:
    """Fire ``transitions`` in order from ``start`` (default: the initial marking)."""
    m = net.initial if start is None else start
    for t in transitions:
        m = fire(net, m, t)
    return m


def can_fire(net: Net, marking: Marking) -> set[str]:
    """The names of the transitions ``marking`` enables."""
    return {t.name for t in enabled(net, marking)}


def explore(net: Net, limit: int = 50_000) -> tuple[dict[Marking, tuple[int, ...]],
                                                   list[Marking]]:
    """Every reachable marking with a shortest trace to it, and the dead markings, both in
    breadth-first order."""
    space = breadth_first(net, limit)
    if space is None:
        raise AssertionError(f"net {net.name!r} has more than {limit} markings")
    return space, dead(net, space)


def trace_to(net: Net, space: dict[Marking, tuple[int, ...]], m: Marking) -> list[str]:
    """The names of the shortest firing sequence ``explore`` found to ``m``."""
    return [net.transitions[t].name for t in space[m]]


def step(net: Net, marking: Marking, name: str) -> Marking:
    """Fire ``name``: a transition, or the one enabled colour variant of a logical one."""
    if name in net.transition_index:
        return fire(net, marking, name)
    options = [t for t in enabled(net, marking) if t.logical == name]
    if len(options) != 1:
        raise AssertionError(f"{len(options)} enabled variants of {name!r}: "
                             f"{[t.name for t in options]}")
    return fire(net, marking, options[0])


def steps(net: Net, *names: str, start: Marking | None = None) -> Marking:
    """Fire ``names`` in order with :func:`step`."""
    m = net.initial if start is None else start
    for name in names:
        m = step(net, m, name)
    return m
