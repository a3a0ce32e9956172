"""Property tests of your own graphs and nodes: hypothesis strategies and pytest helpers.

* :func:`graphs` draws random graphs of one level (``sdf+``, ``hfg``, ``afg``) built from
  *your* node types, wired at random wherever the graph accepts a connection, every
  required input fed; each drawn graph validates and compiles.
* :func:`messages` draws random messages of a port's declared type (``int``, ``float``,
  ``str``, lists, tuples, dicts, unions, dataclasses such as ``Pose``, numpy arrays ...),
  each one a value the runtime's type check accepts.
* :func:`assert_proved` proves properties of a graph (or net) in a test and fails with the
  shortest trace told in graph terms, as ``petriflow check`` prints it.

The strategies need `hypothesis <https://hypothesis.readthedocs.io>`_ (the ``test``
extra); :func:`assert_proved` needs nothing more than petriflow.

>>> from petriflow import Graph, Input, Output, node
>>> @node
... def camera() -> int: ...
>>> @node
... def show(image: int) -> None: ...
>>> g = Graph("demo")
>>> _ = g.connect(g.add(camera, "cam").out, g.add(show, "show").image)
>>> sorted(assert_proved(g, "deadlock", "safe"))
['deadlock', 'safe']
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import types
import typing
import warnings
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from petriflow.errors import GraphError, GraphWarning, PetriflowError
from petriflow.graph import Graph, Node, PortRef
from petriflow.graph._graph import LEVELS
from petriflow.graph._ports import Port
from petriflow.graph._types import conforms
from petriflow.nets import Net

if TYPE_CHECKING:
    from hypothesis.strategies import SearchStrategy

    from petriflow.check import Result

__all__ = ["PROPERTIES", "assert_proved", "graphs", "messages"]

#: The properties :func:`assert_proved` proves, as ``petriflow check --property`` names them.
PROPERTIES = ("deadlock", "safe", "live", "no-dead-transitions", "reversible")

#: Longest list, tuple, dict or array side :func:`messages` draws.
_MAX_SIZE = 8


def _hypothesis() -> Any:
    try:
        import hypothesis.strategies as st
    except ImportError:  # the test extra is not installed
        raise ImportError("petriflow.testing's strategies need hypothesis: pip install "
                          "hypothesis (or petriflow[test])") from None
    return st


def messages(port: PortRef | Port | Any, *, finite: bool = True) -> SearchStrategy[Any]:
    """A hypothesis strategy of messages of ``port``'s declared type.

    ``port`` is a port of a graph (``graph.handle("k").x``), a port declaration
    (``Input(float)``) or a type.  ``finite`` keeps floats (alone or inside arrays) finite;
    ``finite=False`` adds NaN and the infinities.  Every message drawn conforms to the type
    as the runtime checks it (:func:`petriflow.graph.conforms`).

    >>> from hypothesis import given
    >>> from petriflow.graph import Input
    >>> @given(messages(Input(list[int])))
    ... def test_lists(value):
    ...     assert isinstance(value, list) and all(isinstance(v, int) for v in value)
    >>> test_lists()
    """
    st = _hypothesis()
    tp = port.type if isinstance(port, PortRef | Port) else port
    strategy: SearchStrategy[Any] = _strategy(st, tp, finite).filter(
        lambda value: conforms(value, tp))
    return strategy


def _strategy(st: Any, tp: Any, finite: bool) -> Any:
    floats = st.floats(allow_nan=not finite, allow_infinity=not finite, width=64)
    if tp is Any or tp is object:
        return st.one_of(st.none(), st.booleans(), st.integers(), floats,
                         st.text(max_size=_MAX_SIZE))
    if tp is float:
        return floats
    if tp is type(None) or tp is None:
        return st.none()
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        return st.one_of(*(_strategy(st, a, finite) for a in args))
    if origin in (list, Sequence, Iterable):
        return st.lists(_strategy(st, args[0] if args else Any, finite), max_size=_MAX_SIZE)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return st.lists(_strategy(st, args[0], finite), max_size=_MAX_SIZE).map(tuple)
        return st.tuples(*(_strategy(st, a, finite) for a in args))
    if origin in (dict, Mapping):
        key, value = args if args else (Any, Any)
        return st.dictionaries(_strategy(st, key, finite), _strategy(st, value, finite),
                               max_size=_MAX_SIZE)
    array = _array_strategy(tp, finite)
    if array is not None:
        return array
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        hints = typing.get_type_hints(tp)
        fields = {f.name: _strategy(st, hints.get(f.name, Any), finite)
                  for f in dataclasses.fields(tp) if f.init}
        return st.builds(tp, **fields)
    return st.from_type(tp)


def _array_strategy(tp: Any, finite: bool) -> Any:
    try:
        import numpy as np
        from hypothesis.extra import numpy as hnp
    except ImportError:
        return None
    if tp is not np.ndarray and typing.get_origin(tp) is not np.ndarray:
        return None
    st = _hypothesis()
    elements = st.floats(-1e6, 1e6) if finite else st.floats(width=64)
    return hnp.arrays(np.float64, hnp.array_shapes(max_dims=2, max_side=_MAX_SIZE),
                      elements=elements)


def graphs(node_types: Sequence[type[Node] | Graph], *, level: str = "sdf+",
           min_nodes: int = 1, max_nodes: int = 5, max_connections: int = 10,
           name: str = "random") -> SearchStrategy[Graph]:
    """A hypothesis strategy of random graphs of ``level`` made of ``node_types``.

    Each graph has ``min_nodes`` to ``max_nodes`` nodes of the given types (node classes or
    sub-graphs; at ``afg`` some initially active), up to ``max_connections`` random
    connections wherever the graph accepts one (a connection the level, the port types or
    a synchronous cycle forbid is simply not made), and every required input left
    unconnected fed from an output of a node already there or of a new node of a type
    without required inputs.  Each graph drawn validates and compiles; wiring that can
    deadlock by its contracts alone is drawn too (its :class:`~petriflow.errors.GraphWarning`
    is not raised here), so that a property test may find it.

    >>> from hypothesis import given, settings
    >>> from petriflow import Input, Output, node
    >>> @node
    ... def source() -> int: ...
    >>> @node
    ... def double(x: int) -> int: ...
    >>> @settings(max_examples=5, deadline=None)
    ... @given(graphs([source, double], max_nodes=3))
    ... def test_small(graph):
    ...     assert 1 <= len(graph.nodes) and graph.level == "sdf+"
    >>> test_small()
    """
    st = _hypothesis()
    kinds = list(node_types)
    if not kinds or not all(isinstance(k, Graph) or (isinstance(k, type) and issubclass(
            k, Node)) for k in kinds):
        raise GraphError(f"graphs() needs a non-empty sequence of node types (Node "
                         f"subclasses or sub-graphs), got {node_types!r}",
                         rule="node-types")
    if level not in LEVELS:
        raise GraphError(f"graphs(level={level!r}): the levels are {', '.join(LEVELS)}",
                         rule="level")
    if not (isinstance(min_nodes, int) and isinstance(max_nodes, int)
            and 1 <= min_nodes <= max_nodes):
        raise GraphError(f"graphs(min_nodes={min_nodes!r}, max_nodes={max_nodes!r}): give "
                         f"1 <= min_nodes <= max_nodes", rule="sizes")
    feeders = [k for k in kinds if not any(not p.optional for p in _spec(k).inputs)
               and _spec(k).outputs]
    if not feeders and any(not p.optional for k in kinds for p in _spec(k).inputs):
        raise GraphError("graphs(): no node type without required inputs has an output, so "
                         "no required input could be fed; add a source type",
                         rule="node-types")

    def draw_graph(draw: Any) -> Graph:
        g = Graph(name, level=typing.cast(Any, level))
        for i in range(draw(st.integers(min_nodes, max_nodes))):
            kind = draw(st.sampled_from(kinds))
            g.add(kind, f"{_type_name(kind)}{i}", active=level == "afg" and draw(st.booleans()))
        for _ in range(draw(st.integers(0, max_connections))):
            sources, targets = _ends(g)
            if not sources or not targets:
                break
            src, dst = draw(st.sampled_from(sources)), draw(st.sampled_from(targets))
            active = level == "afg" and draw(st.booleans())
            # a connection the graph refuses leaves it as it was: draw the next one
            with contextlib.suppress(GraphError):
                g.connect(src, dst, active=active)
        _feed(g, draw, st, feeders)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", GraphWarning)
                g.validate()
                from petriflow.compile import compile_graph

                compile_graph(g, colours=True)
        except PetriflowError:  # e.g. a feature above the level: draw another graph
            from hypothesis import reject

            reject()
        return g

    strategy: SearchStrategy[Graph] = st.composite(draw_graph)()
    return strategy


def _spec(kind: type[Node] | Graph) -> Any:
    if isinstance(kind, Graph):
        from petriflow.graph._graph import _graph_spec

        return _graph_spec(kind, False)
    return kind.spec


def _type_name(kind: type[Node] | Graph) -> str:
    text = kind.name if isinstance(kind, Graph) else kind.__name__
    ident = "".join(c if c.isalnum() or c == "_" else "_" for c in text.lower())
    return ident if ident[:1].isalpha() else f"n_{ident}"


def _ends(g: Graph) -> tuple[list[PortRef], list[PortRef]]:
    sources: list[PortRef] = []
    targets: list[PortRef] = []
    for nid, inst in g.nodes.items():
        for p in inst.spec.ports():
            ref = g.port(nid, p.name)
            (sources if ref.kind in ("output", "event") else targets).append(ref)
    return sources, targets


def _feed(g: Graph, draw: Any, st: Any, feeders: list[type[Node] | Graph]) -> None:
    """Connect every required input left open: from an output already in the graph where
    one fits, else from a new node of a feeder type."""
    for nid, inst in list(g.nodes.items()):
        for decl in inst.spec.inputs:
            ref = g.port(nid, decl.name)
            if decl.optional or g.incoming(ref):
                continue
            outputs = [s for s in _ends(g)[0] if s.kind == "output" and s.owner != nid]
            for src in draw(st.permutations(outputs)) if outputs else []:
                try:
                    g.connect(src, ref)
                    break
                except GraphError:
                    continue
            else:
                fitting = [(kind, out.name) for kind in feeders for out in _spec(kind).outputs
                           if _connects(g.level, kind, out.name, inst.type, decl.name)]
                if not fitting:
                    from hypothesis import reject

                    reject()
                kind, out = draw(st.sampled_from(fitting))
                g.connect(g.add(kind, f"feed_{nid}_{decl.name}")[out], ref)


def _connects(level: str, kind: type[Node] | Graph, out: str,
              target: type[Node] | Graph, port: str) -> bool:
    """Whether output ``out`` of a ``kind`` node may feed input ``port`` of a ``target``
    node (the port types agree), tried on a scratch graph."""
    probe = Graph("probe", level=typing.cast(Any, level))
    try:
        probe.connect(probe.add(kind, "a")[out], probe.add(target, "b")[port])
    except GraphError:
        return False
    return True


def _check(net: Net, prop: str, max_states: int | None, timeout: float | None) -> Result:
    from petriflow import check

    budget: dict[str, Any] = {"max_states": max_states, "timeout": timeout, "progress": False}
    if prop == "deadlock":
        return check.check_deadlock(net, structural=True, **budget)
    if prop == "safe":
        return check.check_safe(net, structural=True, **budget)
    if prop == "live":
        return check.prove_live(net) or check.check_live(net, **budget)
    if prop == "no-dead-transitions":
        return check.find_dead_transitions(net, **budget)
    return check.check_reversible(net, **budget)


def _failure(name: str, result: Result) -> str:
    from petriflow.check import explain_marking, explain_trace

    head = f"{name}: {result.property} {result.verdict.value}"
    if result.inconclusive:
        return (f"{head} ({result.stats.states} states: {result.reason}); not proved: give "
                f"a larger max_states or timeout")
    trace = result.trace
    if trace is None:
        dead = result.details.get("dead")
        what = f": dead transitions {', '.join(map(str, dead))}" if isinstance(dead, list) \
            else ""
        return f"{head}{what} (proved by {result.stats.method}, no trace)"
    steps = f"{len(trace)} step" + ("" if len(trace) == 1 else "s")
    ending = "dead marking" if result.property == "deadlock" else "final marking"
    lines = [f"{head} after {steps}:"]
    lines += [f"    {line}" for line in explain_trace(trace)]
    lines.append(f"  {ending}:")
    lines += [f"    {line}" for line in explain_marking(trace.net, trace.final)]
    return "\n".join(lines)


def assert_proved(model: Graph | Net, *properties: str, prune: Iterable[str] = (),
                  max_states: int | None = 1_000_000, timeout: float | None = 60.0
                  ) -> dict[str, Result]:
    """Prove ``properties`` (default ``"deadlock", "safe"``; see :data:`PROPERTIES`) of a
    graph (compiled at its colour level, as ``petriflow check`` does) or a net, or fail.

    A violated property raises :class:`AssertionError` with its shortest trace and final
    marking in graph terms; an inconclusive one (the budget ran out) fails too, saying
    which budget to raise.  ``prune`` forces execution pruning on these nodes (``petriflow
    check --prune``).  The :class:`~petriflow.errors.GraphWarning` of wiring that can
    deadlock by its contracts alone is not raised: the proof says whether it does.
    Returns the results by property when all hold.

    >>> from petriflow.nets import Net
    >>> assert_proved(Net.from_arcs(pre={"t": ["p"]}, initial={"p": 1}), "deadlock")
    Traceback (most recent call last):
    ...
    AssertionError: net: deadlock violated after 1 step:
        1. t fired
      dead marking:
    """
    __tracebackhide__ = True  # pytest shows the failing test's line, not this helper's
    chosen = properties or ("deadlock", "safe")
    unknown = [p for p in chosen if p not in PROPERTIES]
    if unknown:
        raise GraphError(f"assert_proved: unknown property {unknown[0]!r}; choose from "
                         f"{', '.join(PROPERTIES)}", rule="property")
    if isinstance(model, Graph):
        from petriflow.compile import compile_graph

        forced = dict.fromkeys(prune, True)
        with warnings.catch_warnings():
            # wiring that can deadlock by its contracts alone warns; here the proof decides
            warnings.simplefilter("ignore", GraphWarning)
            net = compile_graph(model, colours=True, pruning=forced or True)
        name = f"graph {model.name!r}"
    elif isinstance(model, Net):
        if tuple(prune):
            raise GraphError("assert_proved: prune applies to graphs, not to nets",
                             rule="prune")
        net, name = model, model.name
    else:
        raise GraphError(f"assert_proved needs a Graph or a Net, got {model!r:.60}",
                         rule="model")
    if max_states is not None and not (isinstance(max_states, int) and max_states >= 1):
        raise GraphError(f"assert_proved(max_states={max_states!r}): give a whole number "
                         f">= 1 or None", rule="budget")
    if timeout is not None and not (isinstance(timeout, int | float) and timeout > 0
                                    and math.isfinite(timeout)):
        raise GraphError(f"assert_proved(timeout={timeout!r}): give seconds > 0 or None",
                         rule="budget")
    results = {prop: _check(net, prop, max_states, timeout) for prop in chosen}
    failed = [_failure(name, r) for r in results.values() if not r.holds]
    if failed:
        raise AssertionError("\n".join(failed))
    return results
