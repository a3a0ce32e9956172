"""Drawing nets as Graphviz graphs in the visual language of the dissertation.

The figures of chapter 3 (3.5-3.17) draw a compiled net this way, and so does
:func:`render`:

- places are circles holding their tokens (dots for one to three, a number above that;
  the colour of the token for colour variants, e.g. ``B`` or ``⊥``), transitions thin bars;
- a place's colour says what it is for (:data:`ROLE_CATEGORIES`, after SEMANTICS.md
  section 1 and the text around figure 3.8): enabling places are red, places that carry
  data are blue, notification places are grey, everything else is plain;
- read arcs are the bold synchronisation arcs of figure 3.11 (no arrowhead: nothing
  flows along them), and the arcs of a node's ``lock`` are its double lines; arc weights
  above 1 are written on the arc;
- data flows left to right; the places and transitions of one graph element (a node ``k``,
  a connection ``src.port->dst.port``) sit in a box of their own, the parts of an event or
  slot (element ``k.e``) inside the box of ``k``, and a connection's box is grey like the
  connection of figure 3.7;
- colour variants (places and transitions whose ``logical`` is set) are folded back into
  their logical place or transition, so a colour-level net reads like the figures.

Rendering to DOT source needs nothing but the ``graphviz`` Python package; SVG, PDF and PNG
need Graphviz's ``dot`` program.  The returned :class:`graphviz.Digraph` shows itself in
Jupyter.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import graphviz

from petriflow.errors import ExportError, NetError
from petriflow.nets._firing import enabled
from petriflow.nets._net import Marking, Net, Place, Transition

__all__ = [
    "CATEGORY_STYLES",
    "DRAWING_SUFFIXES",
    "ROLE_CATEGORIES",
    "drawing_data",
    "place_category",
    "render",
    "render_to_file",
    "waiting_elements",
    "write_drawing",
]

#: What a place is for, by its ``role`` (SEMANTICS.md section 1): ``"enabling"`` places say
#: a node, connection or event may go on (``enabled``, ``lock``), ``"data"`` places carry
#: messages along a connection (``in``, ``buf``, ``out``), ``"notification"`` places carry
#: notifications back up-stream (``sent``, ``notify``, ``nin``, ``nback``, ``nout``).  A
#: role not listed here (``busy``, ``active`` ...) or no role is ``"plain"``.
ROLE_CATEGORIES: Mapping[str, str] = MappingProxyType(
    {
        "enabled": "enabling",
        "lock": "enabling",
        "in": "data",
        "buf": "data",
        "out": "data",
        "sent": "notification",
        "notify": "notification",
        "nin": "notification",
        "nback": "notification",
        "nout": "notification",
    }
)

#: Graphviz outline and fill colour of each place category: red enabling places, blue data
#: places, grey notification places, as the dissertation draws them.
CATEGORY_STYLES: Mapping[str, Mapping[str, str]] = MappingProxyType(
    {
        "enabling": MappingProxyType({"color": "#c0392b", "fillcolor": "#f5b7b1"}),
        "data": MappingProxyType({"color": "#1f5f99", "fillcolor": "#aed6f1"}),
        "notification": MappingProxyType({"color": "#6c7a7d", "fillcolor": "#d5d8dc"}),
        "plain": MappingProxyType({"color": "#000000", "fillcolor": "#ffffff"}),
    }
)

_ENABLED_COLOUR = "#1e8449"
_HIGHLIGHT = "#c0392b"
#: Names longer than this (characters) are broken before their bracket.
_LABEL_WIDTH = 14
_DOT_FORMATS = (".dot", ".gv")
_BINARY_FORMATS = (".pdf", ".png", ".svg")
#: The suffixes :func:`write_drawing` draws into (lower case).
DRAWING_SUFFIXES = _BINARY_FORMATS + _DOT_FORMATS


def place_category(place: Place) -> str:
    """The drawing category of ``place``: ``"enabling"``, ``"data"``, ``"notification"`` or
    ``"plain"`` (see :data:`ROLE_CATEGORIES`).

    >>> from petriflow.nets import Place
    >>> place_category(Place("a.out->b.in/buf", role="buf")), place_category(Place("p"))
    ('data', 'plain')
    """
    return ROLE_CATEGORIES.get(place.role or "", "plain")


@dataclass
class _Node:
    """One drawn place or transition: a plain one, or the colour variants of a logical one."""

    id: str
    name: str
    element: str | None
    members: list[int] = field(default_factory=list)


def _fold(
    items: Sequence[Place | Transition], kind: str, fold: bool
) -> tuple[list[_Node], list[int]]:
    """The drawn nodes of ``items`` and, per item index, the index of its drawn node."""
    nodes: list[_Node] = []
    by_logical: dict[str, int] = {}
    owner: list[int] = []
    for i, item in enumerate(items):
        if fold and item.logical is not None:
            if item.logical not in by_logical:
                by_logical[item.logical] = len(nodes)
                nodes.append(_Node(f"{kind}{i}", item.logical, item.element))
            index = by_logical[item.logical]
        else:
            index = len(nodes)
            nodes.append(_Node(f"{kind}{i}", item.name, item.element))
        nodes[index].members.append(i)
        owner.append(index)
    return nodes, owner


def _tokens(count: int) -> str:
    # A large dot: the bullet "•" of the label font is too small to see at 10 points.
    return "●" * count if count <= 3 else str(count)


def _variant_tokens(net: Net, members: Sequence[int], marking: Marking) -> str:
    marked = []
    for p in members:
        if marking[p]:
            place = net.places[p]
            colour = place.colour if place.colour is not None else place.name
            marked.append(colour if marking[p] == 1 else f"{marking[p]}×{colour}")
    return ", ".join(marked)


def _short(name: str, element: str | None, group: bool) -> str:
    """The label of a place or transition ``name`` as DOT text (escaped, lines broken)."""
    return "\\n".join(graphviz.escape(line) for line in _short_lines(name, element, group))


def _short_lines(name: str, element: str | None, group: bool) -> list[str]:
    # Inside the box of its element the element's prefix only repeats the box's label, and
    # so does the end of a connection into it (``done[a.e->k.s]`` in the box of ``k.s``).
    if not (group and element is not None and name.startswith(element + "/")):
        return [name]
    short = name[len(element) + 1 :].replace(f"->{element}]", "]")
    if len(short) > _LABEL_WIDTH and "[" in short:
        # a long bracket on a line of its own: labels beside thin bars then overlap less
        head, _, rest = short.partition("[")
        return [head, f"[{rest}"]
    return [short]


def _resolve_marking(net: Net, marking: Mapping[str, int] | Sequence[int] | None) -> Marking:
    if marking is None:
        return net.initial
    if isinstance(marking, Mapping):
        return net.marking(marking)
    counts = tuple(marking)
    if len(counts) != len(net.places) or not all(
        isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in counts
    ):
        raise NetError(
            f"a marking of net {net.name!r} has {len(net.places)} token counts (ints >= 0), "
            f"not {counts!r}"
        )
    return Marking(counts)


def _cluster_path(element: str) -> list[str]:
    """The nested boxes an element sits in, outermost first: ``k.e`` sits inside ``k``.

    A connection id (``src.port->dst.port``) is a box of its own at the top.
    """
    if "->" in element:
        return [element]
    parts = element.split(".")
    return [".".join(parts[: i + 1]) for i in range(len(parts))]


class _Clusters:
    """The tree of element boxes, filled with node statements, written out as subgraphs."""

    def __init__(self, highlight: frozenset[str] = frozenset()) -> None:
        self.highlight = highlight
        self.children: dict[str | None, list[str]] = {}
        self.statements: dict[str | None, list[tuple[str, dict[str, str]]]] = {None: []}

    def add(self, element: str | None, node_id: str, attrs: dict[str, str]) -> None:
        parent: str | None = None
        for box in _cluster_path(element) if element is not None else []:
            if box not in self.statements:
                self.statements[box] = []
                self.children.setdefault(parent, []).append(box)
            parent = box
        self.statements[parent].append((node_id, attrs))

    def emit(self, graph: graphviz.Digraph, box: str | None = None) -> None:
        for node_id, attrs in self.statements[box]:
            graph.node(node_id, **attrs)
        for child in self.children.get(box, []):
            with graph.subgraph(name=f"cluster_{child}") as sub:
                sub.attr(label=graphviz.escape(child), fontname="Helvetica", fontsize="10")
                if "->" in child:
                    sub.attr(style="filled,rounded", color="#b3b6b7", fillcolor="#f2f3f4")
                else:
                    sub.attr(style="rounded", color="#7f8c8d")
                if child in self.highlight:
                    sub.attr(color=_HIGHLIGHT, penwidth="2.5", fontcolor=_HIGHLIGHT)
                self.emit(sub, child)


def render(
    net: Net,
    *,
    marking: Mapping[str, int] | Sequence[int] | None = None,
    highlight_enabled: bool = False,
    group: bool = True,
    fold_colours: bool = True,
    names: bool = True,
    key: bool = True,
    highlight: Iterable[str] = (),
    caption: str | None = None,
) -> graphviz.Digraph:
    """The Graphviz drawing of ``net`` in a marking (default: the initial one).

    Parameters
    ----------
    net
        The net to draw.
    marking
        The tokens to show: a :class:`~petriflow.nets.Marking` (or any sequence of counts
        in place order) or ``{place name: count}``.  Marked places get a thicker outline.
    highlight_enabled
        Draw the transitions that ``marking`` enables in green.
    group
        Put the places and transitions of each graph ``element`` in a box (a Graphviz
        cluster); parts of ``k.e`` inside the box of ``k``.
    fold_colours
        Draw the colour variants of one logical place (transition) as one place
        (transition); a folded place shows the colours of its marked variants.
    names
        Write each place's and transition's name beside it (without the prefix its box
        already names; a long one is broken before its bracket).
    key
        Add a box explaining the place colours, the tokens, the transitions and the arcs.
    highlight
        Graph elements (node ids ``k``, slot or event ids ``k.s``, connection ids) whose
        boxes are drawn red, e.g. those a dead marking leaves waiting
        (:func:`waiting_elements`); they need ``group``.
    caption
        A line written under the drawing (e.g. the property, the verdict and the steps of
        the trace that led to the marking shown).

    Returns
    -------
    graphviz.Digraph
        ``.source`` is the DOT text (no ``dot`` program needed); ``.pipe(format="svg")``
        and Jupyter's display need Graphviz installed.

    Examples
    --------
    >>> from petriflow.nets import NetBuilder
    >>> b = NetBuilder("node")
    >>> b.place("k/enabled", tokens=1, role="enabled", element="k")
    'k/enabled'
    >>> b.transition("k/ti", role="ti", element="k")
    'k/ti'
    >>> b.arc("k/enabled", "k/ti")
    >>> dot = render(b.build(), highlight_enabled=True).source
    >>> "cluster_k" in dot and "#c0392b" in dot and 'label="●"' in dot
    True
    """
    shown = _resolve_marking(net, marking)
    live: set[int] = set()
    if highlight_enabled:
        live = {net.transition_index[t.name] for t in enabled(net, shown)}
    places, place_owner = _fold(net.places, "p", fold_colours)
    transitions, transition_owner = _fold(net.transitions, "t", fold_colours)

    graph = graphviz.Digraph(name=net.name)
    graph.attr(rankdir="LR", forcelabels="true", fontname="Helvetica", fontsize="11",
               nodesep="0.45" if names else "0.3", ranksep="0.35")
    graph.attr("node", fontname="Helvetica", fontsize="10")
    graph.attr("edge", arrowsize="0.6")
    if caption is not None:
        graph.attr(label=graphviz.escape(caption), labelloc="b", labeljust="l",
                   fontsize="12")
    clusters = _Clusters(frozenset(highlight))

    for node in places:
        first = net.places[node.members[0]]
        category = place_category(first)
        folded = first.logical is not None and fold_colours
        count = sum(shown[p] for p in node.members)
        label = _variant_tokens(net, node.members, shown) if folded else _tokens(count)
        attrs = {
            "label": label,
            "shape": "circle",
            "style": "filled",
            "width": "0.35",
            "penwidth": "2.5" if count else "1",
            "tooltip": graphviz.escape(node.name),
            "class": f"place {category}",
            **CATEGORY_STYLES[category],
        }
        if names:
            attrs["xlabel"] = _short(node.name, node.element, group)
        clusters.add(node.element if group else None, node.id, attrs)

    for node in transitions:
        is_live = any(t in live for t in node.members)
        colour = _ENABLED_COLOUR if is_live else "#000000"
        attrs = {
            "label": "",
            "shape": "box",
            "style": "filled",
            "width": "0.08",
            "height": "0.4",
            "fixedsize": "true",
            "color": colour,
            "fillcolor": colour,
            "tooltip": graphviz.escape(node.name),
            "class": "transition enabled" if is_live else "transition",
        }
        if names:
            attrs["xlabel"] = _short(node.name, node.element, group)
        clusters.add(node.element if group else None, node.id, attrs)
    clusters.emit(graph)

    # Folding can map several variant arcs onto one drawn arc; draw it once, with every
    # weight the variants carry when one of them is above 1.
    arcs: dict[tuple[str, str, str], set[int]] = {}
    locks = {places[place_owner[p]].id for p, place in enumerate(net.places)
             if place.role == "lock"}
    for t in range(len(net.transitions)):
        t_id = transitions[transition_owner[t]].id
        for kind, table in (("consume", net.pre), ("produce", net.post), ("read", net.read)):
            for p, w in table[t]:
                p_id = places[place_owner[p]].id
                arc = (t_id, p_id, kind) if kind == "produce" else (p_id, t_id, kind)
                arcs.setdefault(arc, set()).add(w)
    for (source, target, kind), weights in arcs.items():
        attrs = {}
        if max(weights) > 1:
            attrs["label"] = "/".join(str(w) for w in sorted(weights))
        if kind == "read":
            attrs.update(style="bold", penwidth="2.2", arrowhead="none")
        elif source in locks or target in locks:
            attrs["color"] = "#000000:invis:#000000"
        graph.edge(source, target, **attrs)
    if key:
        _key(graph, net, bool(live))
    return graph


def _key(graph: graphviz.Digraph, net: Net, enabled_shown: bool) -> None:
    """A box of one sample of each place category the net has and of the arc kinds."""
    present = {place_category(p) for p in net.places}
    meaning = {"enabling": "enabling (enabled, lock)", "data": "data (in, buf, out)",
               "notification": "notification (sent, notify, n...)", "plain": "other"}
    with graph.subgraph(name="cluster_key") as box:
        box.attr(label="key", style="rounded", color="#7f8c8d", fontname="Helvetica",
                 fontsize="9")
        box.attr("node", fontsize="8", fontname="Helvetica")
        rows = [(f"key/{c}", {"shape": "circle", "style": "filled", "width": "0.2",
                              "label": "", **CATEGORY_STYLES[c]}, meaning[c])
                for c in CATEGORY_STYLES if c in present]
        rows.append(("key/token", {"shape": "circle", "width": "0.2", "label": "●",
                                   "penwidth": "2.5"}, "● token (a number above 3)"))
        rows.append(("key/t", {"shape": "box", "style": "filled", "width": "0.06",
                               "height": "0.25", "fixedsize": "true", "label": "",
                               "fillcolor": "#000000"}, "transition"))
        if enabled_shown:
            rows.append(("key/te", {"shape": "box", "style": "filled", "width": "0.06",
                                    "height": "0.25", "fixedsize": "true", "label": "",
                                    "color": _ENABLED_COLOUR, "fillcolor": _ENABLED_COLOUR},
                         "enabled transition"))
        for node_id, attrs, text in rows:
            box.node(node_id, **attrs)
            box.node(node_id + "/text", graphviz.escape(text), shape="plaintext")
            box.edge(node_id, node_id + "/text", style="invis")
        arcs = [("consume / produce", {}),
                ("read (synchronisation)", {"style": "bold", "penwidth": "2.2",
                                            "arrowhead": "none"}),
                ("a node's lock", {"color": "#000000:invis:#000000"})]
        for i, (text, attrs) in enumerate(arcs):
            box.node(f"key/arc{i}", "", shape="point", width="0.03")
            box.node(f"key/arc{i}/text", graphviz.escape(text), shape="plaintext")
            box.edge(f"key/arc{i}", f"key/arc{i}/text", **attrs)


def waiting_elements(net: Net, marking: Sequence[int]) -> frozenset[str]:
    """The graph elements ``marking`` leaves holding something: nodes that hold their lock,
    run a handler or wait for notifications, connections that hold a message or a
    notification, slots and events under way (a marked place of a role other than
    ``enabled``).  In a dead marking these are the elements that wait on one another.

    >>> from petriflow.nets import NetBuilder
    >>> b = NetBuilder("n")
    >>> b.place("k/lock", tokens=1, role="lock", element="k")
    'k/lock'
    >>> b.place("j/enabled", tokens=1, role="enabled", element="j")
    'j/enabled'
    >>> net = b.build()
    >>> sorted(waiting_elements(net, net.initial))
    ['k']
    """
    return frozenset(
        place.element for place, count in zip(net.places, marking, strict=True)
        if count and place.element is not None and place.role not in (None, "enabled")
    )


def render_to_file(
    net: Net,
    path: str | Path,
    *,
    marking: Mapping[str, int] | Sequence[int] | None = None,
    highlight_enabled: bool = False,
    group: bool = True,
    fold_colours: bool = True,
    names: bool = True,
    key: bool = True,
    highlight: Iterable[str] = (),
    caption: str | None = None,
) -> Path:
    """Draw ``net`` into ``path``; the suffix picks the format: ``.svg``, ``.pdf``, ``.png``,
    or ``.dot``/``.gv`` for the DOT source.

    The keyword arguments are those of :func:`render`.  Raises
    :class:`~petriflow.errors.ExportError` for an unknown suffix, or for a drawing format
    when Graphviz's ``dot`` program is not installed.  Returns the path written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from petriflow.nets import Net
    >>> net = Net.from_arcs(pre={"t": ["p"]}, initial={"p": 1})
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     out = render_to_file(net, pathlib.Path(folder) / "net.dot")
    ...     out.read_text(encoding="utf-8").startswith("digraph net")
    True
    """
    graph = render(net, marking=marking, highlight_enabled=highlight_enabled, group=group,
                   fold_colours=fold_colours, names=names, key=key, highlight=highlight,
                   caption=caption)
    return write_drawing(graph, path)


def write_drawing(drawing: graphviz.Digraph, path: str | Path) -> Path:
    """Write any Graphviz drawing (a net's or a graph's) to ``path``, format by suffix.

    ``.dot``/``.gv`` write the DOT source and need nothing else; ``.svg``, ``.pdf`` and
    ``.png`` need Graphviz's ``dot``.  Raises :class:`~petriflow.errors.ExportError` for
    an unknown suffix, a missing ``dot`` or a failing one.  Returns the path written,
    the only file written (``dot`` runs on a pipe, with no temporary files).
    """
    path = Path(path)
    path.write_bytes(drawing_data(drawing, path))
    return path


def drawing_data(drawing: graphviz.Digraph, path: str | Path) -> bytes:
    """The bytes :func:`write_drawing` would write to ``path`` (so that a command drawing
    several files can fail before it writes any).

    >>> from petriflow.nets import Net
    >>> drawing_data(render(Net.from_arcs(pre={"t": ["p"]})), "n.dot")[:11]
    b'digraph net'
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in _DOT_FORMATS + _BINARY_FORMATS:
        accepted = ", ".join(_BINARY_FORMATS + _DOT_FORMATS)
        raise ExportError(
            f"cannot render to {str(path)!r}: unknown suffix {path.suffix or '(none)'!r}; "
            f"use one of {accepted}"
        )
    if suffix in _DOT_FORMATS:
        source: str = drawing.source
        return source.encode("utf-8")
    try:
        data: bytes = drawing.pipe(format=suffix[1:])
    except graphviz.ExecutableNotFound:
        raise ExportError(
            f"cannot render to {str(path)!r}: {suffix[1:].upper()} needs Graphviz's 'dot' "
            f"program, which is not on PATH; install Graphviz or write a .dot file"
        ) from None
    except graphviz.CalledProcessError as error:
        raise ExportError(f"cannot render to {str(path)!r}: dot failed: {error}") from None
    return data
