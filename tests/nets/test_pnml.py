"""PNML reading and writing: the MCC models, the format's rules, and the round trip."""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Callable
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petriflow.errors import ExportError, PnmlError
from petriflow.nets import Net, NetBuilder, Place, Transition, fire
from petriflow.nets.pnml import PTNET_TYPE, parse_pnml, read_pnml, to_pnml, write_pnml
from tests.conftest import MCC_DIR as MCC

KNOWN = list(csv.DictReader((MCC / "known.csv").read_text().splitlines()))


def doc(body: str, *, type_: str = PTNET_TYPE, page: bool = True) -> str:
    inner = f'<page id="page">{body}</page>' if page else body
    return (f'<?xml version="1.0"?>\n<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml">'
            f'\n<net id="n" type="{type_}">\n{inner}\n</net>\n</pnml>\n')


def marked(ident: str, tokens: int | str) -> str:
    return f'<place id="{ident}"><initialMarking><text>{tokens}</text></initialMarking></place>'


def arc(ident: str, source: str, target: str, weight: int | str | None = None) -> str:
    inscription = "" if weight is None else f"<inscription><text>{weight}</text></inscription>"
    return f'<arc id="{ident}" source="{source}" target="{target}">{inscription}</arc>'


# -- the MCC models --------------------------------------------------------------------


@pytest.mark.parametrize("row", KNOWN, ids=[r["model"] for r in KNOWN])
def test_reads_every_mcc_model_with_the_published_counts(row: dict[str, str]) -> None:
    net = read_pnml(MCC / f"{row['model']}.pnml")
    assert len(net.places) == int(row["places"])
    assert len(net.transitions) == int(row["transitions"])
    assert max(net.initial) <= int(row["max_tokens_in_place"])
    assert parse_pnml(to_pnml(net)) == net


def test_kanban_keeps_its_2000_token_markings() -> None:
    net = read_pnml(MCC / "Kanban-PT-02000.pnml")
    assert net.describe_marking(net.initial) == {"P1": 2000, "P2": 2000, "P3": 2000, "P4": 2000}


def test_mcc_names_are_ids_and_the_first_firing_matches_the_file() -> None:
    net = read_pnml(MCC / "Sudoku-PT-AN01.pnml")
    assert [p.name for p in net.places] == ["Rows_0_0", "Board_0_0_0", "Cells_0_0",
                                             "Columns_0_0"]
    assert net.name == "Sudoku-PT-AN01"
    after = fire(net, net.initial, "select_0_0_0")
    assert net.describe_marking(after) == {"Board_0_0_0": 1}


# -- reading ---------------------------------------------------------------------------


def test_reads_weights_markings_and_defaults() -> None:
    net = parse_pnml(doc(marked("p", 3) + '<place id="q"/><transition id="t"/>'
                         + arc("a1", "p", "t", 2) + arc("a2", "t", "q")))
    assert net.describe_marking(net.initial) == {"p": 3}
    assert net.pre == (((0, 2),),) and net.post == (((1, 1),),) and net.read == ((),)
    assert net.name == "n" and [t.name for t in net.transitions] == ["t"]


def test_graphics_names_and_foreign_toolspecific_data_are_ignored() -> None:
    body = (
        '<place id="p"><name><graphics><offset x="1" y="2"/></graphics><text>P one</text>'
        '</name><graphics><position x="3" y="4"/></graphics>'
        '<initialMarking><graphics/><text> 1 </text></initialMarking>'
        '<toolspecific tool="other" version="9"><whatever a="b"><deep/></whatever>'
        "</toolspecific></place>"
        '<transition id="t"><name><text>T</text></name></transition>'
        + arc("a", "p", "t")
        + '<toolspecific tool="nupn" version="1.1"><size places="1"/></toolspecific>'
    )
    net = parse_pnml(doc(body))
    assert net == Net.from_arcs(pre={"t": ["p"]}, initial={"p": 1}, name="n")


def test_nested_pages_flatten_and_references_resolve_through_chains() -> None:
    body = (
        '<page id="outer">' + marked("p", 1) + '<transition id="t"/>'
        '<page id="inner"><referencePlace id="rp1" ref="rp2"/>'
        '<referenceTransition id="rt" ref="t"/><place id="q"/></page></page>'
        '<page id="other"><referencePlace id="rp2" ref="p"/>'
        + arc("a1", "rp1", "rt") + arc("a2", "rt", "q") + "</page>"
    )
    net = parse_pnml(doc(body, page=False))
    assert net == Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 1},
                                name="n")


def test_parallel_arcs_add_up() -> None:
    net = parse_pnml(doc('<place id="p"/><transition id="t"/>'
                         + arc("a1", "p", "t") + arc("a2", "p", "t", 2)))
    assert net.pre == (((0, 3),),)


def test_net_name_is_its_label_else_its_id() -> None:
    labelled = doc("").replace("<page", "<name><text>My net</text></name><page")
    assert parse_pnml(labelled).name == "My net"
    assert parse_pnml(doc("")).name == "n"


def test_names_label_uses_labels_and_falls_back_to_ids() -> None:
    body = ('<place id="p1"><name><text>ready</text></name></place><place id="p2"/>'
            '<transition id="t1"><name><text>go</text></name></transition>'
            + arc("a", "p1", "t1"))
    net = parse_pnml(doc(body), names="label")
    assert [p.name for p in net.places] == ["ready", "p2"]
    assert [t.name for t in net.transitions] == ["go"]
    assert [p.name for p in parse_pnml(doc(body)).places] == ["p1", "p2"]


def test_read_pnml_takes_paths_and_binary_or_text_files(tmp_path: Path) -> None:
    text = doc(marked("p", 1))
    target = tmp_path / "one.pnml"
    target.write_text(text, encoding="utf-8")
    expected = Net.from_arcs(initial={"p": 1}, name="n")
    assert read_pnml(target) == read_pnml(str(target)) == expected
    assert read_pnml(io.BytesIO(text.encode())) == read_pnml(io.StringIO(text)) == expected
    with target.open("rb") as handle:
        assert read_pnml(handle) == expected


def test_bytes_follow_the_declared_encoding() -> None:
    text = doc('<place id="p"><name><text>café</text></name></place>').replace(
        '<?xml version="1.0"?>', '<?xml version="1.0" encoding="iso-8859-1"?>')
    net = parse_pnml(text.encode("iso-8859-1"), names="label")
    assert net.places[0].name == "café"


# -- errors: file, line, element -------------------------------------------------------


def line_of(text: str, needle: str) -> int:
    return text[: text.index(needle)].count("\n") + 1


BAD = [
    ("unknown endpoint", '<place id="p"/>\n' + arc("a", "p", "nowhere"), "a",
     "no place, transition or reference node"),
    ("duplicate id", '<place id="p"/>\n<transition id="p"/>', "p", "used twice"),
    ("duplicate arc id", '<place id="p"/><transition id="t"/>\n' + arc("p", "p", "t"), "p",
     "used twice"),
    ("bad marking", '\n<place id="p"><initialMarking><text>two</text></initialMarking></place>',
     "p", "expected a whole number >= 0"),
    ("negative marking", "\n" + marked("p", -1), "p", "expected a whole number >= 0"),
    ("marking without text", '\n<place id="p"><initialMarking>3</initialMarking></place>', "p",
     "has no <text>"),
    ("zero inscription", '<place id="p"/><transition id="t"/>\n' + arc("a", "p", "t", 0), "a",
     "expected a whole number >= 1"),
    ("negative inscription", '<place id="p"/><transition id="t"/>\n' + arc("a", "p", "t", -2),
     "a", "expected a whole number >= 1"),
    ("place to place", '<place id="p"/><place id="q"/>\n' + arc("a", "p", "q"), "a",
     "joins place 'p' to place 'q'"),
    ("transition to transition", '<transition id="t"/><transition id="u"/>\n'
     + arc("a", "t", "u"), "a", "joins transition"),
    ("arc without target", '<place id="p"/>\n<arc id="a" source="p"/>', "a", "no target"),
    ("place without id", '\n<place/>', "place", "has no id"),
    ("marked transition", '\n<transition id="t"><initialMarking><text>1</text>'
     "</initialMarking></transition>", "t", "only places hold tokens"),
    ("reference cycle", '\n<referencePlace id="r1" ref="r2"/><referencePlace id="r2" ref="r1"/>'
     '<transition id="t"/>' + arc("a", "r1", "t"), "r2", "references r1 -> r2 -> r1 form a cycle"),
    ("reference to the wrong kind", '<transition id="t"/>\n<referencePlace id="r" ref="t"/>'
     + arc("a", "r", "t"), "r", "expected a place"),
    ("reference to nothing", '<transition id="t"/>\n<referencePlace id="r" ref="x"/>'
     + arc("a", "r", "t"), "r", "no place or transition"),
    ("marking of 2**64", "\n" + marked("p", 2**64), "p",
     "expected a whole number >= 0 and <= 9223372036854775807 (2**63 - 1"),
    ("marking of 2**63", "\n" + marked("p", 2**63), "p", "is '9223372036854775808'; expected"),
    ("inscription of 5,000 digits", '<place id="p"/><transition id="t"/>\n'
     + arc("a", "p", "t", "9" * 5000), "a", "is '9999999999999999'...'99999999' (5000 characters)"),
    ("parallel arcs beyond 2**63 - 1", '<place id="p"/><transition id="t"/>\n'
     + arc("a", "p", "t", 2**62) + arc("b", "p", "t", 2**62), "b",
     "the arcs from 'p' to 't' weigh 9223372036854775808 together"),
    ("reference to a reference of the other kind",
     '<place id="p"/><referencePlace id="rp" ref="p"/>\n'
     '<referenceTransition id="rt" ref="rp"/>' + arc("a", "p", "rt"), "rt",
     "expected a transition or a reference to one"),
]


@pytest.mark.parametrize(("body", "element", "message"), [b[1:] for b in BAD],
                         ids=[b[0] for b in BAD])
def test_malformed_nets_name_file_line_and_element(body: str, element: str, message: str) -> None:
    text = doc(body)
    with pytest.raises(PnmlError, match=re.escape(message)) as caught:
        parse_pnml(text, file="model.pnml")
    error = caught.value
    assert error.file == "model.pnml" and error.element == element
    assert error.line is not None and error.line >= 4
    assert str(error).startswith(f"model.pnml:{error.line}: ")


def test_the_largest_count_is_read_and_zeros_lead_harmlessly() -> None:
    net = parse_pnml(doc(marked("p", 2**63 - 1) + marked("q", "0" * 5000 + "7")))
    assert net.initial == (2**63 - 1, 7)


def test_pages_nested_beyond_the_recursion_limit_flatten_in_order() -> None:
    depth = 5000
    body = ("".join(f'<page id="g{i}"><place id="p{i}"/>' for i in range(depth))
            + "</page>" * depth + '<place id="last"/>')
    net = parse_pnml(doc(body))
    assert [p.name for p in net.places] == [f"p{i}" for i in range(depth)] + ["last"]


def test_the_line_is_the_offending_elements() -> None:
    text = doc('<place id="p"/>\n\n\n' + arc("broken", "p", "ghost"))
    with pytest.raises(PnmlError) as caught:
        parse_pnml(text)
    assert caught.value.line == line_of(text, 'id="broken"')


def test_not_well_formed_xml_gives_the_line() -> None:
    text = doc('<place id="p">\n<name></place>')
    with pytest.raises(PnmlError, match="not well-formed XML: mismatched tag") as caught:
        parse_pnml(text, file="bad.pnml")
    assert caught.value.line == line_of(text, "<name></place>")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('<pnml xmlns="http://www.pnml.org/version-2009/grammar/pnml"/>', "has no <net>"),
        ("<petri/>", "root is <petri>, not <pnml>"),
        (doc("", type_="http://www.pnml.org/version-2009/grammar/symmetricnet"),
         "petriflow reads P/T nets"),
        (doc("").replace("</pnml>", f'<net id="m" type="{PTNET_TYPE}"/></pnml>'),
         "holds 2 nets ('n', 'm')"),
        ("", "not well-formed XML: no element found"),
    ],
    ids=["missing net", "wrong root", "not a P/T net", "two nets", "empty"],
)
def test_documents_that_hold_no_single_pt_net_are_refused(text: str, message: str) -> None:
    with pytest.raises(PnmlError, match=re.escape(message)):
        parse_pnml(text)


def test_repeated_labels_are_refused_when_naming_by_label() -> None:
    body = ('<place id="p1"><name><text>x</text></name></place>'
            '<place id="p2"><name><text>x</text></name></place>')
    with pytest.raises(PnmlError, match="places 'p1' and 'p2' are both named 'x'") as caught:
        parse_pnml(doc(body), names="label")
    assert caught.value.element == "p2"
    assert [p.name for p in parse_pnml(doc(body)).places] == ["p1", "p2"]


def test_an_unknown_naming_scheme_is_refused() -> None:
    with pytest.raises(PnmlError, match="expected 'id' or 'label'"):
        parse_pnml(doc(""), names="name")  # type: ignore[arg-type]


def test_a_missing_file_is_an_os_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        read_pnml(tmp_path / "absent.pnml")


# -- petriflow's toolspecific data -----------------------------------------------------


def petriflow(body: str, version: str = "1") -> str:
    return f'<toolspecific tool="petriflow" version="{version}">{body}</toolspecific>'


def petriflow2(body: str) -> str:
    """Version 2 data: the records in petriflow's namespace (what ``to_pnml`` writes)."""
    records = re.sub(r"<(/?)(\w)", r"<\1pf:\2", body)
    return (f'<toolspecific tool="petriflow" version="2" xmlns:pf="urn:x-petriflow:pnml:2">'
            f"{records}</toolspecific>")


def with_tool(nodes: str, tool: str) -> str:
    return doc(nodes).replace("</page>", "</page>" + tool)


LOOP = '<place id="p"/><transition id="t"/>' + arc("a1", "p", "t") + arc("a2", "t", "p")


def test_read_records_turn_self_loops_back_into_read_arcs() -> None:
    net = parse_pnml(with_tool(LOOP, petriflow('<read place="p" transition="t" weight="1" '
                                               'consume="0"/>')))
    assert net.read == (((0, 1),),) and net.pre == ((),) and net.post == ((),)
    plain = parse_pnml(doc(LOOP))
    assert plain.pre == plain.post == (((0, 1),),) and plain.read == ((),)


@pytest.mark.parametrize(
    ("tool", "message"),
    [
        (petriflow('<read place="p" transition="t" weight="2" consume="0"/>'),
         "needs an arc of weight 2 from the place"),
        (petriflow('<read place="t" transition="p" weight="1" consume="0"/>'),
         "expected a place id and a transition id"),
        (petriflow('<read place="p" transition="t" weight="0" consume="0"/>'),
         "weight='0'; expected a whole number >= 1"),
        (petriflow('<read place="p" transition="t" consume="0"/>'), "has no weight attribute"),
        (petriflow('<place ref="q" name="x"/>'), "the net has no place with that id"),
        (petriflow('<place ref="t" name="x"/>'), "the net has no place with that id"),
        (petriflow('<place ref="p"/>'), "has no name attribute"),
        (petriflow('<place ref="p" name="x"/><place ref="p" name="y"/>'),
         "describes place 'p' twice"),
        (petriflow("<colours/>"), "unknown element <colours>"),
        (petriflow("", version="3"), "version '3' cannot be read"),
        (petriflow('<place ref="p" name="x"/>', version="2"),
         "has <place> in namespace 'http://www.pnml.org/version-2009/grammar/pnml'"),
        (petriflow("") + petriflow(""), "two <toolspecific tool='petriflow'>"),
    ],
    ids=["weights disagree", "ends swapped", "zero weight", "no weight", "unknown ref",
         "ref of the wrong kind", "no name", "described twice", "unknown record", "version",
         "version 2 outside its namespace", "twice"],
)
def test_inconsistent_petriflow_data_is_refused(tool: str, message: str) -> None:
    with pytest.raises(PnmlError, match=re.escape(message)) as caught:
        parse_pnml(with_tool(LOOP, tool), file="f.pnml")
    assert caught.value.line is not None


@pytest.mark.parametrize("wrap", [petriflow, petriflow2], ids=["version 1", "version 2"])
def test_records_restore_names_and_attributes(wrap: Callable[[str], str]) -> None:
    tool = wrap('<net name=" spaced "/><place ref="p" name="c/buf[⊥]" role="buffer" '
                     'element="c" logical="c/buf" colour="⊥"/><transition ref="t" name="k/ti" '
                     'role=""/>')
    net = parse_pnml(with_tool(LOOP, tool))
    assert net.name == " spaced "
    assert net.places == (Place("c/buf[⊥]", "buffer", "c", "c/buf", "⊥"),)
    assert net.transitions == (Transition("k/ti", ""),)


def test_to_pnml_writes_the_documented_elements() -> None:
    builder = NetBuilder("pipe line")
    builder.place("c/buf[⊥]", tokens=1, role="buffer", element="c", logical="c/buf", colour="⊥")
    builder.place("q")
    builder.transition("k/ti", role="ti")
    builder.arc("c/buf[⊥]", "k/ti")
    builder.read_arc("c/buf[⊥]", "k/ti", 3)
    builder.arc("k/ti", "q", 2)
    text = to_pnml(builder.build())
    assert '<net id="pipe_line" type="http://www.pnml.org/version-2009/grammar/ptnet">' in text
    assert '<place id="c_buf___"><name><text>c/buf[⊥]</text></name>' in text
    assert '<arc id="arc" source="c_buf___" target="k_ti"><inscription><text>3</text>' in text
    assert '<arc id="arc_2" source="k_ti" target="c_buf___"><inscription><text>2</text>' in text
    assert ('<toolspecific tool="petriflow" version="2" xmlns:pf="urn:x-petriflow:pnml:2">'
            in text)
    assert ('<pf:place ref="c_buf___" name="c/buf[⊥]" role="buffer" element="c" '
            'logical="c/buf" colour="⊥"/>') in text
    assert '<pf:read place="c_buf___" transition="k_ti" weight="3" consume="1"/>' in text


def test_a_namespace_aware_scan_sees_only_the_real_places_and_transitions() -> None:
    # A reader that looks for every PNML place and transition in the whole document (as
    # ElementTree's iter does) must not count petriflow's records of them as more nodes.
    builder = NetBuilder("scan")
    builder.place("p", tokens=1, role="buffer")
    builder.place("q")
    builder.transition("t", role="ti")
    builder.arc("p", "t")
    builder.arc("t", "q")
    builder.read_arc("q", "t")
    root = ElementTree.fromstring(to_pnml(builder.build()))
    ns = "{http://www.pnml.org/version-2009/grammar/pnml}"
    assert [e.get("id") for e in root.iter(f"{ns}place")] == ["p", "q"]
    assert [e.get("id") for e in root.iter(f"{ns}transition")] == ["t"]
    assert len(list(root.iter(f"{ns}net"))) == 1
    tool = "{urn:x-petriflow:pnml:2}"
    assert [e.get("ref") for e in root.iter(f"{tool}place")] == ["p", "q"]


def test_data_written_before_arg_gets_it_from_the_name() -> None:
    tool = petriflow2('<place ref="p" name="k/state[s]" role="final" element="k"/>'
                      '<transition ref="t" name="k.s/fire[a.x->k.s]" role="fire" '
                      'element="k.s"/>')
    net = parse_pnml(with_tool(LOOP, tool))
    assert net.places[0].arg == "s" and net.transitions[0].arg == "a.x->k.s"
    # a name not of the compiler's form is left alone
    odd = parse_pnml(with_tool(LOOP, petriflow2('<place ref="p" name="p[1]" role="x" '
                                                'element="k"/>')))
    assert odd.places[0].arg is None


def test_version_1_petriflow_data_is_still_read() -> None:
    # Earlier releases wrote the records in the PNML namespace, under version "1".
    tool = petriflow('<net name="old"/><place ref="p" name="c/buf" role="buffer"/>'
                     '<read place="p" transition="t" weight="1" consume="0"/>', version="1")
    net = parse_pnml(with_tool(LOOP, tool))
    assert net.name == "old" and net.places == (Place("c/buf", "buffer"),)
    assert net.read == (((0, 1),),)


def test_names_xml_cannot_carry_are_refused() -> None:
    net = Net.from_arcs(places=["bell\x07"])
    with pytest.raises(ExportError, match="place name 'bell\\\\x07'"):
        to_pnml(net)
    with pytest.raises(ExportError, match="the role of place 'p'"):
        to_pnml(Net("n", [Place("p", role="\x00")], [], (), (), (), [0]))


def test_a_place_and_a_transition_may_share_a_name() -> None:
    net = Net("n", [Place("x")], [Transition("x")], (((0, 1),),), ((),), ((),), [1])
    assert parse_pnml(to_pnml(net)) == net


def test_write_pnml_and_read_pnml_round_trip(tmp_path: Path) -> None:
    net = Net.from_arcs(pre={"t": {"p": 2}}, read={"t": ["r"]}, initial={"p": 2, "r": 1})
    write_pnml(net, tmp_path / "n.pnml")
    assert read_pnml(tmp_path / "n.pnml") == net


# -- the round trip, over random nets --------------------------------------------------

# What XML 1.0 can carry, spaces and line breaks included, plus the compiler's own naming.
xml_text = st.text(
    st.characters(blacklist_categories=("Cs", "Cc", "Cn")) | st.sampled_from("\t\n\r /[]⊥_"),
    max_size=6,
)
names = st.one_of(st.sampled_from(["c/buf[⊥]", "c/buf[B+]", "k/ti", "k.e/fire[h]", "a_b", "a/b"]),
                  xml_text.filter(bool))
attributes = st.none() | xml_text


@st.composite
def nets(draw: st.DrawFn) -> Net:
    unique = draw(st.lists(names, min_size=1, max_size=9, unique=True))
    split = draw(st.integers(0, len(unique)))
    place_names, transition_names = unique[:split], unique[split:]
    builder = NetBuilder(draw(xml_text))
    for name in place_names:
        values = [draw(attributes) for _ in range(4)]
        builder.place(name, tokens=draw(st.integers(0, 3000)), role=values[0],
                      element=values[1], logical=values[2], colour=values[3])
    for name in transition_names:
        values = [draw(attributes) for _ in range(4)]
        builder.transition(name, role=values[0], element=values[1], logical=values[2],
                           colour=values[3])
        for kind in ("consume", "produce", "read"):
            chosen = draw(st.lists(st.sampled_from(place_names), unique=True)) if place_names \
                else []
            for place in chosen:
                weight = draw(st.integers(1, 4))
                if kind == "consume":
                    builder.arc(place, name, weight)
                elif kind == "produce":
                    builder.arc(name, place, weight)
                else:
                    builder.read_arc(place, name, weight)
    return builder.build()


@settings(max_examples=150, deadline=None)
@given(nets())
def test_parse_pnml_inverts_to_pnml(net: Net) -> None:
    assert parse_pnml(to_pnml(net)) == net


@settings(max_examples=100, deadline=None)
@given(nets())
def test_other_tools_see_the_same_token_game(net: Net) -> None:
    foreign = re.sub(r'<toolspecific tool="petriflow".*?</toolspecific>', "", to_pnml(net),
                     flags=re.DOTALL)
    seen = parse_pnml(foreign)
    assert seen.read == tuple(() for _ in net.transitions)
    assert np.array_equal(seen.need_matrix, net.need_matrix)
    assert np.array_equal(seen.incidence, net.incidence)
    assert seen.initial == net.initial
