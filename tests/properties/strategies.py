"""Hypothesis strategies for random Petri nets and their firing sequences.

Import them from any test::

    from tests.properties.strategies import firing_sequences, nets, safe_nets

- :func:`nets`: any place/transition net, with arc weights and read arcs (a read arc may
  share a place with a consuming arc of the same transition), small enough to explore;
- :func:`safe_nets`: ordinary nets that are 1-safe in every reachable marking, built as
  synchronised products of state machines (below), so the bitset fast path applies;
- :func:`firing_sequences`: random walks from a net's initial marking.

Place names are ``p0, p1, ...`` and transition names ``t0, t1, ...`` in index order.
"""

from __future__ import annotations

from hypothesis import strategies as st

from petriflow.nets import Net, NetBuilder, enabled, fire

__all__ = ["firing_sequences", "nets", "safe_nets"]


@st.composite
def nets(
    draw: st.DrawFn,
    *,
    max_places: int = 6,
    max_transitions: int = 6,
    max_weight: int = 3,
    max_tokens: int = 3,
    read_arcs: bool = True,
    name: str = "random",
) -> Net:
    """A random P/T net: at least one place and one transition, weights up to ``max_weight``.

    Every transition gets a random subset of places to consume from, produce into and (with
    ``read_arcs``) read, each with a random weight; so source transitions (no input),
    sinks, self-loops and isolated places all occur.  Initial counts are ``0..max_tokens``.
    ``max_weight=1`` gives ordinary nets.
    """
    n_places = draw(st.integers(1, max_places))
    n_transitions = draw(st.integers(1, max_transitions))
    weights = st.integers(1, max_weight)
    kinds = ("consume", "produce", "read") if read_arcs else ("consume", "produce")
    builder = NetBuilder(name)
    for p in range(n_places):
        builder.place(f"p{p}", tokens=draw(st.integers(0, max_tokens)))
    for t in range(n_transitions):
        builder.transition(f"t{t}")
    for t in range(n_transitions):
        for kind in kinds:
            chosen = draw(st.sets(st.integers(0, n_places - 1), max_size=min(3, n_places)))
            for p in sorted(chosen):
                w = draw(weights)
                if kind == "consume":
                    builder.arc(f"p{p}", f"t{t}", w)
                elif kind == "produce":
                    builder.arc(f"t{t}", f"p{p}", w)
                else:
                    builder.read_arc(f"p{p}", f"t{t}", w)
    return builder.build()


@st.composite
def safe_nets(
    draw: st.DrawFn,
    *,
    max_components: int = 4,
    max_component_places: int = 4,
    max_transitions: int = 6,
    read_arcs: bool = True,
    name: str = "safe",
) -> Net:
    """A random ordinary net that is 1-safe in every reachable marking.

    The places are split into *components*, each holding at most one token initially
    (almost always one).  Each component first gets a cycle of local transitions that moves
    its token round its places, so walks do not die at once; then up to
    ``max_transitions`` more transitions each pick some components and, in each, one place
    to take the token from and one to put it on (the same place makes a self-loop); with
    ``read_arcs`` a transition may also read places of components it does not move in.
    Each component's places carry an S-invariant with at most one token, so no place ever
    holds two: a synchronised product of state machines, which covers state machines (one
    component), marked-graph style forks and joins (a transition moving in several
    components at once), conflicts, deadlocks and dead transitions.
    """
    n_components = draw(st.integers(1, max_components))
    components: list[list[int]] = []
    for _ in range(n_components):
        first = sum(len(c) for c in components)
        components.append(list(range(first, first + draw(st.integers(1, max_component_places)))))
    builder = NetBuilder(name)
    for places in components:
        unmarked = draw(st.integers(0, 9)) == 9
        marked = None if unmarked else draw(st.sampled_from(places))
        for p in places:
            builder.place(f"p{p}", tokens=int(p == marked))
    moves: list[tuple[dict[int, tuple[int, int]], set[int]]] = [
        ({c: (p, places[(i + 1) % len(places)])}, set())
        for c, places in enumerate(components)
        for i, p in enumerate(places)
    ]
    for _ in range(draw(st.integers(0, max_transitions))):
        moved = draw(st.sets(st.integers(0, n_components - 1), min_size=1,
                             max_size=n_components))
        steps = {c: (draw(st.sampled_from(components[c])), draw(st.sampled_from(components[c])))
                 for c in sorted(moved)}
        others = [c for c in range(n_components) if c not in moved]
        reads: set[int] = set()
        if read_arcs and others:
            for c in sorted(draw(st.sets(st.sampled_from(others), max_size=2))):
                reads.add(draw(st.sampled_from(components[c])))
        moves.append((steps, reads))
    for t, (steps, reads) in enumerate(moves):
        builder.transition(f"t{t}")
        for source, target in steps.values():
            builder.arc(f"p{source}", f"t{t}")
            builder.arc(f"t{t}", f"p{target}")
        for p in sorted(reads):
            builder.read_arc(f"p{p}", f"t{t}")
    return builder.build()


@st.composite
def firing_sequences(draw: st.DrawFn, net: Net, *, max_length: int = 20) -> tuple[str, ...]:
    """A random firing sequence of ``net`` from its initial marking (transition names).

    Each step fires one of the transitions the current marking enables; the walk stops
    after a drawn length of ``0..max_length`` steps or at a dead marking.  Shrinking makes
    the sequence shorter and prefers transitions earlier in net order.
    """
    length = draw(st.integers(0, max_length))
    marking = net.initial
    sequence: list[str] = []
    while len(sequence) < length:
        choices = enabled(net, marking)
        if not choices:
            break
        transition = draw(st.sampled_from(choices))
        marking = fire(net, marking, transition)
        sequence.append(transition.name)
    return tuple(sequence)
