"""Split one compiled net into the shares of a graph's parts.

Every transition belongs to the part of the graph node it comes from; a connection's
transitions are split at its buffer: ``c/i`` and ``c/ni`` (taking the message, handing the
notification on) belong to the source's part, ``c/o`` and ``c/no`` (delivering the message,
taking the notification) to the target's.  A place belongs to the part whose transitions
consume or read it.  The split is valid only when that part is unique for every place:
then no two parts ever compete for a token, the parts' firing sequences interleave into
a firing sequence of the one net, and the only places a part fills for another are a
connection's buffer ``c/buf[...]`` (the message or ``⊥`` and its activity modifier, going
forward) and ``c/nback`` (the notification, coming back).  Those are the *links*, one per
connection and direction, that a deployment carries between processes.

An activity graph's init port (``*init``) goes with the nodes it starts, which must be in
one part.  A pipelined connection (SEMANTICS.md section 11) is cut the same way: its
``c/nin`` is made by the target's ``ti`` instead of its ``ni``, a transition of the
target's part as well, so it crosses nothing more.  A place that another part would fill
and that is no buffer or notification is refused (:class:`~petriflow.errors.DeployError`
naming it) rather than carried.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from petriflow.compile import compile_graph
from petriflow.errors import DeployError
from petriflow.graph import Graph
from petriflow.nets import Net

__all__ = ["Link", "Partition", "load_parts", "partition", "parts_template"]

#: what a part may be called: a dora node id, and a file name for its record
_PART_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_-]{0,62}")


@dataclass(frozen=True, slots=True)
class Link:
    """The tokens one connection carries from one part to another in one direction.

    ``places`` are the place names (colour variants of ``c/buf``, or ``c/nback``), ``id``
    the dora output (and input) that carries them.
    """

    id: str
    connection: str
    direction: str  # "forward" (message or ⊥, with its modifier) or "back" (notification)
    source: str
    target: str
    places: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class Partition:
    """A graph's net split into parts (see the module docstring); built by :func:`partition`."""

    net: Net
    parts: Mapping[str, tuple[str, ...]]
    node_part: Mapping[str, str]
    transition_part: tuple[str, ...]
    place_part: tuple[str, ...]
    links: tuple[Link, ...]

    def links_into(self, part: str) -> tuple[Link, ...]:
        """The links whose tokens ``part`` receives."""
        return tuple(k for k in self.links if k.target == part)

    def links_from(self, part: str) -> tuple[Link, ...]:
        """The links whose tokens ``part`` sends."""
        return tuple(k for k in self.links if k.source == part)


def _top(element: str) -> str:
    """The top-level graph node an element (node, port, sub-graph member) belongs to."""
    return element.split(":", 1)[0].split(".", 1)[0]


def _sides(connection: str) -> tuple[str, str]:
    src, dst = connection.split("->", 1)
    return _top(src), _top(dst)


def load_parts(path: str | Path) -> dict[str, list[str]]:
    """Read a parts map from a TOML file: ``part = ["node", ...]`` lines (or a ``[parts]``
    table of them).

    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d, "parts.toml")
    ...     _ = f.write_text('robot = ["a"]\\nbase = ["b", "c"]\\n')
    ...     load_parts(f)
    {'robot': ['a'], 'base': ['b', 'c']}
    """
    path = Path(path)
    try:
        data: dict[str, Any] = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise DeployError(f"cannot read the parts map {str(path)!r}: {error}") from None
    except tomllib.TOMLDecodeError as error:
        raise DeployError(f"the parts map {str(path)!r} is not TOML: {error}") from None
    table = data.get("parts", data)
    if not isinstance(table, dict):
        raise DeployError(f"{str(path)!r}: 'parts' is {type(table).__name__}; give a table "
                          f"of part = [node ids]")
    out: dict[str, list[str]] = {}
    for part, nodes in table.items():
        if not (isinstance(nodes, list) and all(isinstance(n, str) for n in nodes)):
            raise DeployError(f"{str(path)!r}: part {part!r} is {nodes!r}; give a list of "
                              f"node ids, as in {part} = [\"a\", \"b\"]", part=part)
        out[part] = nodes
    return out


def parts_template(graph: Graph) -> str:
    """A starting parts map (TOML) that puts every node of ``graph`` in a part of its own.

    >>> from petriflow.graph import Graph, node
    >>> @node
    ... def a() -> int:
    ...     return 1
    >>> g = Graph("g"); _ = g.add(a, "src")
    >>> print(parts_template(g), end="")
    # parts of graph 'g': part = [node ids]; every node in exactly one part
    src = ["src"]
    """
    lines = [f"# parts of graph {graph.name!r}: part = [node ids]; every node in exactly "
             f"one part"]
    for k in graph.nodes:
        name = re.sub(r"[^A-Za-z0-9_-]", "_", k)
        if not name[:1].isalpha():
            name = f"part_{name}"
        lines.append(f'{name} = ["{k}"]')
    return "\n".join(lines) + "\n"


def _check_parts(graph: Graph, parts: Mapping[str, Any]) -> dict[str, str]:
    if not isinstance(parts, Mapping) or not parts:
        raise DeployError(f"graph {graph.name!r}: the parts map is empty; give part = "
                          f"[node ids] for every node (petriflow deploy --parts-template)")
    node_part: dict[str, str] = {}
    nodes = list(graph.nodes)
    for part, members in parts.items():
        if not isinstance(part, str) or not _PART_NAME.fullmatch(part):
            raise DeployError(f"part name {part!r} is not allowed: a part is named by a letter "
                              f"then letters, digits, '_' or '-' (at most 63)", part=str(part))
        if isinstance(members, str) or not all(isinstance(m, str) for m in members):
            raise DeployError(f"part {part!r}: give a list of node ids, not {members!r}",
                              part=part)
        for k in members:
            if k not in graph.nodes:
                raise DeployError(f"part {part!r} names node {k!r}, which graph "
                                  f"{graph.name!r} does not have; its nodes are: "
                                  f"{', '.join(nodes)}", node=k, part=part)
            if k in node_part:
                raise DeployError(f"node {k!r} is in two parts, {node_part[k]!r} and "
                                  f"{part!r}; put it in one", node=k, part=part)
            node_part[k] = part
    missing = [k for k in nodes if k not in node_part]
    if missing:
        raise DeployError(f"graph {graph.name!r}: node {missing[0]!r} is in no part; every "
                          f"node needs one (missing: {', '.join(missing)})", node=missing[0])
    for port, declared in graph.ports.items():
        if not declared.init:
            raise DeployError(f"graph {graph.name!r} has graph port {port!r}: a deployed "
                              f"graph is closed (its environment is nodes of its own, such "
                              f"as a bag player); use it as a sub-graph of a closed graph",
                              node=port)
        # an init port (it fires once, at the start) goes with the nodes it starts: its
        # places are taken by its connections' transitions, which are theirs
        label = f"*{port}"
        started = [_top(c.dst.label) for c in graph.connections if c.src.label == label]
        homes = list(dict.fromkeys(node_part[k] for k in started))
        if len(homes) > 1:
            raise DeployError(f"init port {port!r} of graph {graph.name!r} starts nodes of "
                              f"parts {', '.join(map(repr, homes))} ({', '.join(started)}): "
                              f"an init port goes with the nodes it starts, in one part; "
                              f"give each part an init port of its own "
                              f"(graph.add_init(name))", node=label, part=homes[1])
        node_part[label] = homes[0] if homes else next(iter(parts))
    return node_part


def _link_id(index: int, direction: str, connection: str) -> str:
    tail = re.sub(r"[^A-Za-z0-9]+", "_", connection).strip("_")
    return f"{'f' if direction == 'forward' else 'b'}{index}_{tail}"[:63]


def partition(graph: Graph, parts: Mapping[str, Any], net: Net | None = None) -> Partition:
    """Split ``graph``'s colour-level net by ``parts`` (``{part: [node ids]}``).

    Raises :class:`~petriflow.errors.DeployError` for a node in no part or in two, a node
    the graph lacks, a place two parts would consume, or a place one part would fill for
    another that is no connection's buffer or notification (it names the place).

    >>> from petriflow.graph import Graph, node
    >>> @node
    ... def a() -> int:
    ...     return 1
    >>> @node
    ... def b(x: int) -> None: ...
    >>> g = Graph("g"); c = g.connect(g.add(a, "a").out, g.add(b, "b").x)
    >>> split = partition(g, {"p": ["a"], "q": ["b"]})
    >>> [(k.direction, k.source, k.target, k.places) for k in split.links]
    [('forward', 'p', 'q', ('a.out->b.x/buf[B]',)), ('back', 'q', 'p', ('a.out->b.x/nback',))]
    """
    node_part = _check_parts(graph, parts)
    net = compile_graph(graph, colours=True) if net is None else net
    t_part: list[str] = []
    for tr in net.transitions:
        element = tr.element
        if element is None:
            raise AssertionError(f"transition {tr.name!r} names no graph element")
        if "->" in element:
            src, dst = _sides(element)
            side = src if tr.role in ("i", "ni") else dst
            other = dst if side == src else src
            t_part.append(node_part[other if side.startswith("*") else side])
        else:
            t_part.append(node_part[_top(element)])
    p_part: list[str] = []
    for p, place in enumerate(net.places):
        users = {t_part[t] for t in (*net.consumers[p], *net.readers[p])}
        if len(users) > 1:
            raise DeployError(f"place {place.name!r} would be taken by parts "
                              f"{', '.join(sorted(users))}: a split may not cut a node, a "
                              f"slot or an event; move {place.element!r} into one part",
                              place=place.name)
        if not users:
            users = {t_part[t] for t in net.producers[p]} or {t_part[0]}
        p_part.append(users.pop())
    grouped: dict[tuple[str, str, str, str], list[str]] = {}
    for p, place in enumerate(net.places):
        for t in net.producers[p]:
            if t_part[t] != p_part[p]:
                element = place.element or place.name
                direction = "back" if place.role == "nback" else "forward"
                if place.role not in ("buf", "nback"):
                    raise DeployError(f"place {place.name!r} ({place.role}) would be filled "
                                      f"by part {t_part[t]!r} for part {p_part[p]!r}: a "
                                      f"deployment carries only a connection's buffer "
                                      f"forward and its notification back; move "
                                      f"{element!r} into one part", place=place.name)
                key = (element, direction, t_part[t], p_part[p])
                names = grouped.setdefault(key, [])
                if place.name not in names:
                    names.append(place.name)
    links = tuple(Link(_link_id(i, d, c), c, d, s, r, tuple(names))
                  for i, ((c, d, s, r), names) in enumerate(grouped.items()))
    by_part = {part: tuple(k for k in graph.nodes if node_part[k] == part) for part in parts}
    return Partition(net, by_part, node_part, tuple(t_part), tuple(p_part), links)
