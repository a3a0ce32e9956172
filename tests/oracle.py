"""The tests' reachability oracle: a plain breadth-first search over ``enabled`` and ``fire``.

Import it from any test::

    from tests.oracle import breadth_first, dead, fireable, iter_breadth_first

It uses nothing of ``petriflow.check`` (no bitsets, no stored levels, no reductions), so a
checker's answers are compared with a search that shares no code with the checker's own.
Breadth first, the first trace found to a marking is a shortest one.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Iterator

from petriflow.nets import Marking, Net, enabled, fire

__all__ = ["breadth_first", "dead", "fireable", "iter_breadth_first"]


def iter_breadth_first(
    net: Net,
    *,
    start: Marking | None = None,
    follow: Callable[[Marking], bool] | None = None,
) -> Iterator[tuple[Marking, tuple[int, ...]]]:
    """Every marking reachable from ``start`` (default: the initial marking), each with a
    shortest trace to it (transition indices), in the order the search finds them.

    ``start`` comes first, with the empty trace.  A successor for which ``follow`` is false
    is neither yielded nor fired from: ``follow=Marking.is_safe`` searches 1-safe firings
    only.  On an unbounded net this never ends; take a prefix (``itertools.islice``) or use
    :func:`breadth_first` with a cap.
    """
    first = net.initial if start is None else start
    trace: dict[Marking, tuple[int, ...]] = {first: ()}
    yield first, ()
    queue = deque([first])
    while queue:
        m = queue.popleft()
        for t in enabled(net, m):
            n = fire(net, m, t)
            if n not in trace and (follow is None or follow(n)):
                trace[n] = (*trace[m], net.transition_id(t))
                yield n, trace[n]
                queue.append(n)


def breadth_first(
    net: Net,
    cap: int | None = None,
    *,
    start: Marking | None = None,
    follow: Callable[[Marking], bool] | None = None,
) -> dict[Marking, tuple[int, ...]] | None:
    """Every marking :func:`iter_breadth_first` finds with its shortest trace, in the order
    found; ``None`` once it finds more than ``cap`` (a net with exactly ``cap`` markings is
    complete).  Without a cap it never returns ``None``, and never ends on unbounded nets."""
    space: dict[Marking, tuple[int, ...]] = {}
    for m, steps in iter_breadth_first(net, start=start, follow=follow):
        if cap is not None and len(space) == cap:
            return None
        space[m] = steps
    return space


def dead(net: Net, markings: Iterable[Marking]) -> list[Marking]:
    """The markings of ``markings`` that enable nothing, in their order."""
    return [m for m in markings if not enabled(net, m)]


def fireable(net: Net, markings: Iterable[Marking]) -> set[str]:
    """The names of the transitions some marking of ``markings`` enables."""
    return {t.name for m in markings for t in enabled(net, m)}
