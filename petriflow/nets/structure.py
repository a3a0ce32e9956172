"""Structural classes of Petri nets: ordinary, pure, state machines, marked graphs, free choice.

The classes follow T. Murata, "Petri nets: properties, analysis and applications",
Proc. IEEE 77(4), 1989, section IV-B (and J. Desel, J. Esparza, *Free Choice Petri Nets*,
1995, for the extended free-choice class).  Writing ``•x`` for the input and ``x•`` for the
output elements of a node ``x`` in the flow relation ``F``:

- *ordinary*: every arc weight is 1;
- *pure* (self-loop free): no place is both an input and an output of one transition;
- *state machine*: ordinary, and ``|•t| = |t•| = 1`` for every transition ``t``;
- *marked graph*: ordinary, and ``|•p| = |p•| = 1`` for every place ``p``;
- *free choice*: ordinary, and for every arc ``(p, t)``: ``p• = {t}`` or ``•t = {p}``
  (two transitions sharing an input place have no other input place);
- *extended free choice*: ordinary, and ``p1• ∩ p2• ≠ ∅`` implies ``p1• = p2•``.

**Read arcs.**  The classic definitions know no read arcs.  Here a read arc ``(p, t)``
counts as its standard expansion into a self-loop, a consuming arc ``p -> t`` plus a
producing arc ``t -> p`` (the way a P/T-only tool sees a contextual net): ``p`` belongs to
both ``•t`` and ``t•``.  So a net with a read arc is never pure, a reader of ``p`` is in
``p•`` (it competes with ``p``'s consumers for the free-choice classes, which is sound: a
consumer of ``p`` does disable its readers), and a transition that reads one place and
consumes another has two input places.  A read arc of weight ``r`` on a place ``t`` also
consumes ``c`` tokens from is a loop only when ``r > c``; otherwise consuming already tests
for the tokens and the arc adds nothing to the flow relation.  *Ordinary* is about the arcs
as declared, read arcs included (``Net.is_ordinary``, which the bitset fast path needs).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from petriflow.nets._net import Net

__all__ = [
    "StructuralFacts",
    "is_extended_free_choice",
    "is_free_choice",
    "is_marked_graph",
    "is_ordinary",
    "is_pure",
    "is_state_machine",
    "structural_facts",
]


@dataclass(frozen=True, slots=True)
class _Flow:
    """The flow relation ``F`` of a net with its read arcs expanded into self-loops."""

    inputs: tuple[frozenset[int], ...]  # per transition t: •t
    outputs: tuple[frozenset[int], ...]  # per transition t: t•
    place_inputs: tuple[frozenset[int], ...]  # per place p: •p
    place_outputs: tuple[frozenset[int], ...]  # per place p: p•


def _flow(net: Net) -> _Flow:
    inputs, outputs = [], []
    place_inputs: list[set[int]] = [set() for _ in net.places]
    place_outputs: list[set[int]] = [set() for _ in net.places]
    for t in range(len(net.transitions)):
        consumed = dict(net.pre[t])
        ins = set(consumed) | {p for p, _ in net.read[t]}
        # A read arc loops back only where it tests for more than ``t`` consumes anyway.
        outs = {p for p, _ in net.post[t]}
        outs |= {p for p, w in net.read[t] if w > consumed.get(p, 0)}
        inputs.append(frozenset(ins))
        outputs.append(frozenset(outs))
        for p in ins:
            place_outputs[p].add(t)
        for p in outs:
            place_inputs[p].add(t)
    return _Flow(
        tuple(inputs),
        tuple(outputs),
        tuple(frozenset(ts) for ts in place_inputs),
        tuple(frozenset(ts) for ts in place_outputs),
    )


def is_ordinary(net: Net) -> bool:
    """Whether every arc weight of ``net`` (read arcs included) is 1.

    >>> from petriflow.nets import Net
    >>> is_ordinary(Net.from_arcs(pre={"t": {"p": 2}}))
    False
    """
    return net.is_ordinary


def is_pure(net: Net) -> bool:
    """Whether ``net`` has no self-loop: no transition has a place in both ``•t`` and ``t•``.

    A read arc is a self-loop (see the module docstring), so a net with one is not pure.
    Pure nets are the ones the incidence matrix describes completely.

    >>> from petriflow.nets import Net
    >>> is_pure(Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}))
    True
    >>> is_pure(Net.from_arcs(pre={"t": ["p"]}, read={"t": ["q"]}))
    False
    """
    flow = _flow(net)
    return all(not (i & o) for i, o in zip(flow.inputs, flow.outputs, strict=True))


def is_state_machine(net: Net) -> bool:
    """Whether ``net`` is a state machine: ordinary, each transition one input, one output.

    >>> from petriflow.nets import Net
    >>> is_state_machine(Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["q"], "b": ["p"]}))
    True
    >>> is_state_machine(Net.from_arcs(pre={"fork": ["p"]}, post={"fork": ["q", "r"]}))
    False
    """
    if not net.is_ordinary:
        return False
    flow = _flow(net)
    return all(len(i) == 1 == len(o) for i, o in zip(flow.inputs, flow.outputs, strict=True))


def is_marked_graph(net: Net) -> bool:
    """Whether ``net`` is a marked graph: ordinary, each place one input, one output transition.

    >>> from petriflow.nets import Net
    >>> is_marked_graph(Net.from_arcs(pre={"fork": ["p"]}, post={"fork": ["q", "r"]}))
    False
    >>> is_marked_graph(Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["q"], "b": ["p"]}))
    True
    """
    if not net.is_ordinary:
        return False
    flow = _flow(net)
    return all(
        len(i) == 1 == len(o) for i, o in zip(flow.place_inputs, flow.place_outputs, strict=True)
    )


def is_free_choice(net: Net) -> bool:
    """Whether ``net`` is free choice: a shared input place is a transition's only input.

    For every arc ``(p, t)``: ``p• = {t}`` or ``•t = {p}`` (Murata 1989).

    >>> from petriflow.nets import Net
    >>> is_free_choice(Net.from_arcs(pre={"a": ["p"], "b": ["p"]}))
    True
    >>> is_free_choice(Net.from_arcs(pre={"a": ["p"], "b": ["p", "q"]}))
    False
    """
    if not net.is_ordinary:
        return False
    flow = _flow(net)
    return all(
        len(inputs) <= 1 or all(flow.place_outputs[p] == {t} for p in inputs)
        for t, inputs in enumerate(flow.inputs)
    )


def is_extended_free_choice(net: Net) -> bool:
    """Whether ``net`` is extended free choice: places sharing an output share all outputs.

    ``p1• ∩ p2• ≠ ∅`` implies ``p1• = p2•`` (Desel and Esparza 1995).  Every free-choice net
    is extended free choice.

    >>> from petriflow.nets import Net
    >>> is_extended_free_choice(Net.from_arcs(pre={"a": ["p", "q"], "b": ["p", "q"]}))
    True
    >>> is_extended_free_choice(Net.from_arcs(pre={"a": ["p"], "b": ["p", "q"]}))
    False
    """
    if not net.is_ordinary:
        return False
    flow = _flow(net)
    return all(len({flow.place_outputs[p] for p in inputs}) <= 1 for inputs in flow.inputs)


@dataclass(frozen=True, slots=True)
class StructuralFacts:
    """Sizes and structural classes of one net, as ``petriflow info`` shows them.

    ``consume_arcs``, ``produce_arcs`` and ``read_arcs`` count arcs as declared;
    ``initial_tokens`` is the sum of the initial marking and ``marked_places`` the number of
    places it marks; ``max_weight`` is the largest arc weight (0 for a net without arcs).
    The classes are those of :mod:`petriflow.nets.structure`.
    """

    places: int
    transitions: int
    consume_arcs: int
    produce_arcs: int
    read_arcs: int
    max_weight: int
    initial_tokens: int
    marked_places: int
    ordinary: bool
    pure: bool
    state_machine: bool
    marked_graph: bool
    free_choice: bool
    extended_free_choice: bool

    @property
    def arcs(self) -> int:
        """All arcs: consuming, producing and read."""
        return self.consume_arcs + self.produce_arcs + self.read_arcs

    def as_dict(self) -> dict[str, int | bool]:
        """The facts as a plain dict (field order), with ``arcs`` added; ready for JSON."""
        facts: dict[str, int | bool] = asdict(self)
        facts["arcs"] = self.arcs
        return facts


def structural_facts(net: Net) -> StructuralFacts:
    """Sizes, initial tokens and structural classes of ``net``.

    >>> from petriflow.nets import Net
    >>> facts = structural_facts(Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]},
    ...                                        initial={"p": 1}))
    >>> facts.places, facts.arcs, facts.initial_tokens, facts.state_machine
    (2, 2, 1, True)
    """
    weights = [w for table in (net.pre, net.post, net.read) for arcs in table for _, w in arcs]
    return StructuralFacts(
        places=len(net.places),
        transitions=len(net.transitions),
        consume_arcs=sum(len(arcs) for arcs in net.pre),
        produce_arcs=sum(len(arcs) for arcs in net.post),
        read_arcs=sum(len(arcs) for arcs in net.read),
        max_weight=max(weights, default=0),
        initial_tokens=sum(net.initial),
        marked_places=len(net.initial.support()),
        ordinary=is_ordinary(net),
        pure=is_pure(net),
        state_machine=is_state_machine(net),
        marked_graph=is_marked_graph(net),
        free_choice=is_free_choice(net),
        extended_free_choice=is_extended_free_choice(net),
    )
