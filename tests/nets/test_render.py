"""Tests of petriflow/nets/render.py: the DOT drawing of nets, checked statement by statement."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import graphviz
import pytest
from hypothesis import given, settings

from petriflow.errors import ExportError, NetError
from petriflow.nets import Net, NetBuilder, Place
from petriflow.nets.render import (
    CATEGORY_STYLES,
    ROLE_CATEGORIES,
    place_category,
    render,
    render_to_file,
    waiting_elements,
)
from tests.properties.strategies import nets

# -- a small parser for the DOT the graphviz package writes (one statement per line) --------

_ATTR = re.compile(r'(\w+)=("(?:[^"\\]|\\.)*"|[^\s\]]+)')


def _attrs(text: str) -> dict[str, str]:
    return {k: v[1:-1] if v.startswith('"') else v for k, v in _ATTR.findall(text)}


@dataclass
class Dot:
    """Nodes (by id), edges and clusters of a DOT source, with each node's cluster path."""

    nodes: dict[str, dict[str, str]] = field(default_factory=dict)
    edges: list[tuple[str, str, dict[str, str]]] = field(default_factory=list)
    cluster_of: dict[str, tuple[str, ...]] = field(default_factory=dict)
    clusters: dict[tuple[str, ...], dict[str, str]] = field(default_factory=dict)

    def by_tooltip(self, name: str) -> dict[str, str]:
        (node,) = [a for a in self.nodes.values() if a.get("tooltip") == name]
        return node

    def id_of(self, name: str) -> str:
        (node_id,) = [i for i, a in self.nodes.items() if a.get("tooltip") == name]
        return node_id

    def box_of(self, name: str) -> tuple[str, ...]:
        return self.cluster_of[self.id_of(name)]

    def edge(self, source: str, target: str) -> dict[str, str]:
        (attrs,) = [a for s, t, a in self.edges
                    if (s, t) == (self.id_of(source), self.id_of(target))]
        return attrs


def parse(graph: graphviz.Digraph) -> Dot:
    dot = Dot()
    stack: list[str] = []
    for line in graph.source.splitlines():
        line = line.strip()
        if m := re.fullmatch(r'subgraph "?(cluster_.*?)"? \{', line):
            stack.append(m.group(1).removeprefix("cluster_"))
            dot.clusters[tuple(stack)] = {}
        elif line == "}":
            if stack:
                stack.pop()
        elif m := re.fullmatch(r"(\w+) -> (\w+)(?: \[(.*)\])?", line):
            dot.edges.append((m.group(1), m.group(2), _attrs(m.group(3) or "")))
        elif m := re.fullmatch(r"(\w+) \[(.*)\]", line):
            if m.group(1) in ("node", "edge", "graph"):
                continue
            dot.nodes[m.group(1)] = _attrs(m.group(2))
            dot.cluster_of[m.group(1)] = tuple(stack)
        elif stack and "=" in line:
            dot.clusters[tuple(stack)].update(_attrs(line))
    return dot


# -- nets in the shape the compiler gives them (SEMANTICS.md sections 1-4) ------------------


def pipeline(colours: bool = False) -> Net:
    """Source ``a`` with event ``a.tick``, connection ``a.out->b.in``, node ``b``."""
    b = NetBuilder("pipeline")
    c = "a.out->b.in"
    for k in ("a", "b"):
        b.place(f"{k}/enabled", tokens=1, role="enabled", element=k)
        b.place(f"{k}/lock", tokens=1, role="lock", element=k)
        b.place(f"{k}/busy", role="busy", element=k)
        b.place(f"{k}/sent", role="sent", element=k)
        for t in ("ti", "to", "no"):
            b.transition(f"{k}/{t}", role=t, element=k)
    b.place("b/notify", role="notify", element="b")
    b.place("a.tick/enabled", tokens=1, role="enabled", element="a.tick")
    b.transition("a.tick/fire[process]", role="fire", element="a.tick")
    for r in ("in", "enabled", "out", "nin", "nback", "nout"):
        b.place(f"{c}/{r}", tokens=int(r == "enabled"), role=r, element=c)
    b.transition(f"{c}/i", role="i", element=c)
    if colours:
        for colour in ("B", "⊥"):
            b.place(f"{c}/buf[{colour}]", role="buf", element=c, logical=f"{c}/buf",
                    colour=colour)
            b.transition(f"{c}/o[{colour}]", role="o", element=c, logical=f"{c}/o",
                         colour=colour)
            b.arc(f"{c}/buf[{colour}]", f"{c}/o[{colour}]")
            b.arc(f"{c}/o[{colour}]", f"{c}/out")
        b.arc(f"{c}/i", f"{c}/buf[B]")
    else:
        b.place(f"{c}/buf", role="buf", element=c)
        b.transition(f"{c}/o", role="o", element=c)
        b.arc(f"{c}/i", f"{c}/buf")
        b.arc(f"{c}/buf", f"{c}/o")
        b.arc(f"{c}/o", f"{c}/out")
    b.arc("a/enabled", "a/ti")
    b.arc("a/lock", "a/ti")
    b.read_arc("a.tick/enabled", "a/ti")
    b.arc("a/ti", "a/busy")
    b.arc("a/busy", "a/to")
    b.arc("a/to", f"{c}/in")
    b.arc(f"{c}/in", f"{c}/i")
    b.arc(f"{c}/enabled", f"{c}/i")
    b.arc("a.tick/enabled", "a.tick/fire[process]")
    b.read_arc("a/busy", "a.tick/fire[process]")
    b.arc(f"{c}/out", "b/ti")
    return b.build()


# -- the role table --------------------------------------------------------------------------


def test_role_categories_follow_semantics_section_1() -> None:
    by_category: dict[str, set[str]] = {}
    for role, category in ROLE_CATEGORIES.items():
        by_category.setdefault(category, set()).add(role)
    assert by_category == {
        "enabling": {"enabled", "lock"},
        "data": {"in", "buf", "out"},
        "notification": {"sent", "notify", "nin", "nback", "nout"},
    }
    assert set(CATEGORY_STYLES) == {"enabling", "data", "notification", "plain"}
    with pytest.raises(TypeError):
        ROLE_CATEGORIES["busy"] = "data"  # type: ignore[index]


@pytest.mark.parametrize(
    ("role", "category"),
    [("enabled", "enabling"), ("buf", "data"), ("nback", "notification"), ("busy", "plain"),
     (None, "plain")],
)
def test_place_category(role: str | None, category: str) -> None:
    assert place_category(Place("x", role=role)) == category


# -- places, transitions, arcs --------------------------------------------------------------


def test_places_are_circles_coloured_by_role() -> None:
    dot = parse(render(pipeline()))
    for name, category in [("a/enabled", "enabling"), ("a/lock", "enabling"),
                           ("a.out->b.in/buf", "data"), ("a.out->b.in/in", "data"),
                           ("a/sent", "notification"), ("a.out->b.in/nback", "notification"),
                           ("a/busy", "plain")]:
        node = dot.by_tooltip(name)
        assert node["shape"] == "circle"
        assert node["class"] == f"place {category}"
        assert node["color"] == CATEGORY_STYLES[category]["color"]
        assert node["fillcolor"] == CATEGORY_STYLES[category]["fillcolor"]
    assert CATEGORY_STYLES["enabling"]["color"] != CATEGORY_STYLES["data"]["color"]


def test_transitions_are_thin_black_bars() -> None:
    node = parse(render(pipeline())).by_tooltip("a/ti")
    assert (node["shape"], node["label"], node["fillcolor"]) == ("box", "", "#000000")
    assert float(node["width"]) < float(node["height"])


@pytest.mark.parametrize(("count", "label"), [(0, ""), (1, "●"), (2, "●●"), (3, "●●●"),
                                              (4, "4"), (12, "12")])
def test_tokens_are_dots_up_to_three_then_a_number(count: int, label: str) -> None:
    net = Net.from_arcs(places=["p"], initial={"p": count})
    node = parse(render(net)).by_tooltip("p")
    assert node["label"] == label
    assert node["penwidth"] == ("2.5" if count else "1")


def test_a_given_marking_replaces_the_initial_one() -> None:
    net = pipeline()
    shown = parse(render(net, marking={"a/busy": 1}))
    assert shown.by_tooltip("a/busy")["label"] == "●"
    assert shown.by_tooltip("a/enabled")["label"] == ""
    as_tuple = parse(render(net, marking=net.marking({"a/busy": 1})))
    assert as_tuple.nodes == shown.nodes


@pytest.mark.parametrize("marking", [(1, 0), {"nowhere": 1}, {"a/busy": -1}],
                         ids=["too short", "unknown place", "negative"])
def test_bad_markings_are_refused(marking: object) -> None:
    with pytest.raises(NetError):
        render(pipeline(), marking=marking)  # type: ignore[arg-type]


def test_read_arcs_are_bold_without_arrowhead() -> None:
    dot = parse(render(pipeline()))
    read = dot.edge("a.tick/enabled", "a/ti")
    assert (read["style"], read["arrowhead"]) == ("bold", "none")
    assert dot.edge("a/busy", "a.tick/fire[process]")["style"] == "bold"
    plain = dot.edge("a/enabled", "a/ti")
    assert "style" not in plain and "arrowhead" not in plain


def test_consume_and_produce_arcs_point_the_way_tokens_flow() -> None:
    dot = parse(render(pipeline()))
    assert dot.edge("a/ti", "a/busy") == {}
    assert dot.edge("a/busy", "a/to") == {}
    assert len(dot.edges) == sum(1 for _ in pipeline().arcs())


def test_lock_arcs_are_double_lines() -> None:
    dot = parse(render(pipeline()))
    assert dot.edge("a/lock", "a/ti")["color"] == "#000000:invis:#000000"
    assert "color" not in dot.edge("a/enabled", "a/ti")


def test_weights_above_one_are_labels() -> None:
    net = Net.from_arcs(pre={"t": {"p": 3}}, post={"t": ["q"]}, read={"t": {"r": 2}})
    dot = parse(render(net))
    assert dot.edge("p", "t")["label"] == "3"
    assert dot.edge("r", "t")["label"] == "2"
    assert "label" not in dot.edge("t", "q")


def test_enabled_transitions_are_highlighted_on_request() -> None:
    net = pipeline()
    dot = parse(render(net, highlight_enabled=True))
    assert dot.by_tooltip("a/ti")["class"] == "transition enabled"
    assert dot.by_tooltip("a/ti")["fillcolor"] != "#000000"
    assert dot.by_tooltip("a/to")["fillcolor"] == "#000000"
    assert dot.by_tooltip("a.tick/fire[process]")["class"] == "transition"
    plain = parse(render(net))
    assert all(n["fillcolor"] == "#000000" for n in plain.nodes.values()
               if n["class"].startswith("transition"))


def test_highlighting_follows_the_shown_marking() -> None:
    dot = parse(render(pipeline(), marking={"a/busy": 1, "a.tick/enabled": 1},
                       highlight_enabled=True))
    live = {a["tooltip"] for a in dot.nodes.values() if a["class"] == "transition enabled"}
    # a/no, b/to and b/no have no input arc in this fixture: always enabled
    assert live == {"a/to", "a.tick/fire[process]", "a/no", "b/to", "b/no"}


# -- boxes per element -------------------------------------------------------------------------


def test_each_element_is_a_cluster_and_parts_of_k_sit_inside_k() -> None:
    dot = parse(render(pipeline()))
    assert dot.box_of("a/enabled") == ("a",)
    assert dot.box_of("b/ti") == ("b",)
    assert dot.box_of("a.tick/enabled") == ("a", "a.tick")
    assert dot.box_of("a.tick/fire[process]") == ("a", "a.tick")
    assert dot.box_of("a.out->b.in/buf") == ("a.out->b.in",)
    assert dot.clusters[("a",)]["label"] == "a"
    assert dot.clusters[("a", "a.tick")]["label"] == "a.tick"


def test_a_connection_is_a_grey_box() -> None:
    dot = parse(render(pipeline()))
    box = dot.clusters[("a.out->b.in",)]
    assert "filled" in box["style"] and box["fillcolor"] != "#ffffff"
    assert "filled" not in dot.clusters[("b",)]["style"]


def test_elements_without_a_node_of_their_own_still_nest() -> None:
    b = NetBuilder()
    b.place("k.s/busy[c]", role="busy", element="k.s")
    dot = parse(render(b.build()))
    assert dot.box_of("k.s/busy[c]") == ("k", "k.s")


def test_nets_without_elements_and_group_false_have_no_clusters() -> None:
    plain = Net.from_arcs(pre={"t": ["p"]})
    assert "subgraph" not in render(plain, key=False).source
    dot = parse(render(pipeline(), group=False, key=False))
    assert dot.clusters == {} and all(box == () for box in dot.cluster_of.values())


def test_names_drop_the_prefix_their_box_names() -> None:
    net = pipeline()
    grouped = parse(render(net))
    assert grouped.by_tooltip("a/enabled")["xlabel"] == "enabled"
    assert grouped.by_tooltip("a.tick/fire[process]")["xlabel"] == "fire[process]"
    flat = parse(render(net, group=False))
    assert flat.by_tooltip("a/enabled")["xlabel"] == "a/enabled"
    assert "xlabel" not in parse(render(net, names=False)).by_tooltip("a/enabled")


def test_names_with_dot_syntax_are_escaped() -> None:
    net = Net.from_arcs(pre={'say "hi"': ["<b>"]}, post={'say "hi"': ["back\\slash"]})
    dot = parse(render(net))
    assert dot.by_tooltip('say \\"hi\\"')["xlabel"] == 'say \\"hi\\"'
    assert dot.by_tooltip("back\\\\slash")["xlabel"] == "back\\\\slash"
    assert "<b>" in render(net).source


@settings(max_examples=50, deadline=None)
@given(nets())
def test_every_net_draws_each_place_transition_and_arc_once(net: Net) -> None:
    dot = parse(render(net, highlight_enabled=True))
    assert sorted(a["tooltip"] for a in dot.nodes.values()) == sorted(
        [p.name for p in net.places] + [t.name for t in net.transitions]
    )
    assert len(dot.edges) == sum(1 for _ in net.arcs())


@pytest.mark.usefixtures("requires_dot")
def test_odd_names_make_valid_dot() -> None:
    b = NetBuilder('we"ird\\ {net} <x>')
    for name in ['a"b', "c\\d", "{e}", "<f>", "g h", "k/buf[⊥]", "x:y", "-1", "node", "edge",
                 "subgraph"]:
        b.place(name, element='el"em\\x {y}:z')
    b.transition("t:1", element="a.b->c.d")
    b.arc('a"b', "t:1")
    b.read_arc("x:y", "t:1")
    b.arc("t:1", "<f>", 3)
    svg = render(b.build()).pipe(format="svg", encoding="utf-8")
    assert "k/buf[⊥]" in svg and "x:y" in svg


# -- colour variants ---------------------------------------------------------------------------


def test_colour_variants_fold_into_the_logical_place() -> None:
    net = pipeline(colours=True)
    dot = parse(render(net, marking={"a.out->b.in/buf[⊥]": 1}))
    buf = dot.by_tooltip("a.out->b.in/buf")
    assert buf["label"] == "⊥" and buf["class"] == "place data"
    assert buf["xlabel"] == "buf"
    assert [a for a in dot.nodes.values() if "buf[" in a["tooltip"]] == []
    # o[B] and o[⊥] fold into one o; their two arcs into out fold into one
    assert dot.edge("a.out->b.in/o", "a.out->b.in/out") == {}
    assert dot.edge("a.out->b.in/buf", "a.out->b.in/o") == {}
    assert len(dot.edges) == sum(1 for _ in net.arcs()) - 2


def test_a_folded_place_lists_every_marked_variant() -> None:
    net = pipeline(colours=True)
    both = {"a.out->b.in/buf[B]": 1, "a.out->b.in/buf[⊥]": 2}
    assert parse(render(net, marking=both)).by_tooltip("a.out->b.in/buf")["label"] == "B, 2×⊥"
    assert parse(render(net)).by_tooltip("a.out->b.in/buf")["label"] == ""


def test_a_folded_transition_is_enabled_when_a_variant_is() -> None:
    net = pipeline(colours=True)
    dot = parse(render(net, marking={"a.out->b.in/buf[⊥]": 1}, highlight_enabled=True))
    assert dot.by_tooltip("a.out->b.in/o")["class"] == "transition enabled"


def test_folding_can_be_turned_off() -> None:
    dot = parse(render(pipeline(colours=True), fold_colours=False))
    assert dot.by_tooltip("a.out->b.in/buf[⊥]")["xlabel"] == "buf[⊥]"
    assert dot.by_tooltip("a.out->b.in/o[B]")["class"] == "transition"
    assert len(dot.edges) == sum(1 for _ in pipeline(colours=True).arcs())


def test_variants_with_different_weights_show_every_weight() -> None:
    b = NetBuilder()
    b.place("p")
    for colour, w in (("x", 1), ("y", 2)):
        b.transition(f"t[{colour}]", logical="t", colour=colour)
        b.arc("p", f"t[{colour}]", w)
    dot = parse(render(b.build()))
    assert dot.edge("p", "t")["label"] == "1/2"


# -- files -------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".dot", ".gv", ".DOT"])
def test_dot_files_need_no_dot_program(tmp_path: Path, suffix: str,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", "")
    out = render_to_file(pipeline(), tmp_path / f"net{suffix}", highlight_enabled=True)
    assert out == tmp_path / f"net{suffix}"
    assert out.read_text(encoding="utf-8") == render(pipeline(), highlight_enabled=True).source


@pytest.mark.parametrize("name", ["net.jpeg", "net", "net.svg.txt"])
def test_unknown_suffixes_are_refused(tmp_path: Path, name: str) -> None:
    with pytest.raises(ExportError, match=r"unknown suffix .*\.svg, \.dot, \.gv"):
        render_to_file(pipeline(), tmp_path / name)
    assert not (tmp_path / name).exists()


@pytest.mark.parametrize("suffix", [".svg", ".pdf", ".png"])
def test_drawings_without_dot_are_refused_clearly(tmp_path: Path, suffix: str,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(ExportError, match=r"needs Graphviz's 'dot' program") as info:
        render_to_file(pipeline(), tmp_path / f"net{suffix}")
    assert "\n" not in str(info.value)
    assert not (tmp_path / f"net{suffix}").exists()


@pytest.mark.usefixtures("requires_dot")
def test_svg_renders_with_names_classes_and_clusters(tmp_path: Path) -> None:
    out = render_to_file(pipeline(colours=True), tmp_path / "net.svg",
                         marking={"a.out->b.in/buf[B]": 1})
    svg = out.read_text(encoding="utf-8")
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    assert 'class="node place enabling"' in svg
    assert "<title>cluster_a.out&#45;&gt;b.in</title>" in svg
    assert ">B</text>" in svg


@pytest.mark.usefixtures("requires_dot")
@pytest.mark.parametrize(("suffix", "magic"), [(".pdf", b"%PDF"), (".png", b"\x89PNG")])
def test_binary_formats_render(tmp_path: Path, suffix: str, magic: bytes) -> None:
    out = render_to_file(pipeline(), tmp_path / f"net{suffix}")
    assert out.read_bytes().startswith(magic)


@pytest.mark.usefixtures("requires_dot")
def test_jupyter_display_is_svg() -> None:
    bundle = render(pipeline())._repr_mimebundle_()
    assert "<svg" in bundle["image/svg+xml"]


def test_the_key_explains_the_place_colours_tokens_and_arcs() -> None:
    source = render(pipeline()).source
    assert "subgraph cluster_key {" in source and "label=key" in source
    for text in ("enabling (enabled, lock)", "data (in, buf, out)", "notification",
                 "transition", "read (synchronisation)", "a node's lock", "● token"):
        assert text in source, text
    assert "enabled transition" not in source
    assert "enabled transition" in render(pipeline(), highlight_enabled=True).source
    assert "cluster_key" not in render(pipeline(), key=False).source


def test_a_caption_and_highlighted_boxes() -> None:
    net = pipeline()
    dot = parse(render(net, highlight=["a", "a.out->b.in"], caption="deadlock violated"))
    assert dot.clusters[("a",)]["color"] == "#c0392b"
    assert dot.clusters[("a.out->b.in",)]["color"] == "#c0392b"
    assert dot.clusters[("b",)]["color"] != "#c0392b"
    assert 'label="deadlock violated" labeljust=l labelloc=b' in render(
        net, caption="deadlock violated").source


def test_waiting_elements_are_those_holding_more_than_their_enabling() -> None:
    net = pipeline()
    assert waiting_elements(net, net.initial) == frozenset(
        p.element for p in net.places if net.initial[net.place_index[p.name]]
        and p.role != "enabled")
    busy = net.marking({"a/busy": 1})
    assert waiting_elements(net, busy) == {"a"}


def test_a_slot_transition_drops_the_connection_end_its_box_names() -> None:
    b = NetBuilder("slot")
    b.place("k.s/busy[x.e->k.s]", role="busy", element="k.s")
    b.transition("k.s/done[sensor.detected->k.s]", role="done", element="k.s")
    b.arc("k.s/busy[x.e->k.s]", "k.s/done[sensor.detected->k.s]")
    dot = parse(render(b.build()))
    assert dot.by_tooltip("k.s/busy[x.e->k.s]")["xlabel"] == "busy[x.e]"
    assert dot.by_tooltip("k.s/done[sensor.detected->k.s]")["xlabel"] == \
        "done\\n[sensor.detected]"
