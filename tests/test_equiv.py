"""Tests of petriflow/equiv/ beyond FSM equivalence (tests/check/test_fsm_equivalence.py):
observations, model against model, mapping files."""

from __future__ import annotations

import functools
import json
import time
from pathlib import Path

import pytest

from petriflow.compile import compile_graph, fsm_to_afg
from petriflow.equiv import check_equivalent, load_mapping, observe
from petriflow.errors import CheckError
from petriflow.graph import FSM, Event, Graph, Node, load_graph_file
from petriflow.nets import fire_sequence


class Ticker(Node):
    tick = Event(triggered_by="process")

    def process(self) -> None: ...


def sdf() -> tuple[Graph, FSM]:
    g = Graph("sdf")
    t = g.add(Ticker, "t")
    fsm = g.fsm("ctl", states=["off", "on"], initial="off")
    fsm.transition("off", "on", on=t.tick, name="up")
    fsm.transition("on", "off", on=t.tick, name="down")
    return g, fsm


def names(net_graph: Graph, spec: str) -> list[str]:
    net = compile_graph(net_graph, colours=True)
    return sorted(net.transitions[t].name for t in observe(net, spec))


def test_observations_pick_the_firings_they_name() -> None:
    g, fsm = sdf()
    afg = fsm_to_afg(fsm)
    assert names(g, "fsm:ctl.up") == ["ctl/delta[up][E]"]
    assert names(g, "enter:ctl.off") == ["ctl/delta[down][E]"]
    assert names(g, "message:t.tick->ctl.t_tick") == ["t.tick->ctl.t_tick/i[E]"]
    assert names(g, "transition:t/ti") == ["t/ti"]
    assert names(afg, "activity:off.e_up->on.s_up") == ["off.e_up/fire[process][active]"]
    assert names(afg, "activate:on") == ["on.s_up/fire[off.e_up->on.s_up][E+;inactive]"]


@pytest.mark.parametrize(("spec", "message"), [
    ("up", "is not KIND:TARGET"),
    ("fsm:ctl", "write fsm:FSM.TRANSITION"),
    ("fsm:ctl.sideways", "FSM transition 'ctl.sideways', which net 'sdf' does not have; "
                         "it has: down, up"),
    ("enter:ctl.middle", "FSM state 'ctl.middle'"),
    ("activate:t", "active node 't'"),
    ("message:t.tick->x.y", "connection 't.tick->x.y'"),
    ("transition:nope", "transition 'nope'"),
])
def test_an_observation_of_nothing_is_refused(spec: str, message: str) -> None:
    g, _ = sdf()
    with pytest.raises(CheckError, match=message.replace(".", r"\.")):
        observe(compile_graph(g, colours=True), spec)


def test_an_sdf_graph_and_the_afg_of_its_fsm_have_the_same_traces() -> None:
    g, fsm = sdf()
    mapping = {"up": ("fsm:ctl.up", "activity:off.e_up->on.s_up"),
               "down": (["fsm:ctl.down"], ["activity:on.e_down->off.s_down"])}
    afg = fsm_to_afg(fsm)
    assert check_equivalent(g, afg, mapping, equivalence="trace").holds
    assert check_equivalent(g, afg, mapping).holds  # one event: no early commitment


def test_a_difference_is_told_in_both_graphs_terms() -> None:
    g, fsm = sdf()
    afg = fsm_to_afg(fsm)
    mapping = {"up": ("fsm:ctl.up", "activity:off.e_up->on.s_up"),
               "down": ("fsm:ctl.down", "activate:off")}  # init activates off too
    result = check_equivalent(g, afg, mapping, equivalence="trace")
    assert result.violated and result.property == "equivalence"
    assert result.details["trace"] == ("down",) and result.details["side"] == "b"
    assert result.details["a_transitions"] == []
    last = "off.s_init/fire[*init->off.s_init][E+;inactive]"
    assert result.details["b_transitions"][-1] == last  # type: ignore[index]
    assert result.trace is not None and result.trace.names[-1] == last
    assert "graph 'ctl_afg' can do down and graph 'sdf' cannot" in str(
        result.details["explanation"])


def test_a_firing_seen_as_two_labels_is_one_step_of_both() -> None:
    g, _ = sdf()
    mapping = {"up": ("fsm:ctl.up", "fsm:ctl.up"), "any": ("fsm:ctl.down", "fsm:ctl.up")}
    result = check_equivalent(g, g, mapping, equivalence="trace")
    assert result.violated and result.details["trace"] == ("any & up",)


def test_check_equivalent_refuses_bad_mappings() -> None:
    g, _ = sdf()
    with pytest.raises(CheckError, match="at least one label"):
        check_equivalent(g, g, {})
    with pytest.raises(CheckError, match="must be a non-empty string"):
        check_equivalent(g, g, {"tau": ("fsm:ctl.up", "fsm:ctl.up")})
    with pytest.raises(CheckError, match="give \\(observations in a, observations in b\\)"):
        check_equivalent(g, g, {"up": "fsm:ctl.up"})  # type: ignore[dict-item]


def test_mapping_files_in_toml_and_json(tmp_path: Path) -> None:
    toml = tmp_path / "m.toml"
    toml.write_text('equivalence = "weak"\n[labels.up]\na = "fsm:ctl.up"\n'
                    'b = ["activate:on", "activate:off"]\n')
    assert load_mapping(toml) == ({"up": (["fsm:ctl.up"], ["activate:on", "activate:off"])},
                                  "weak")
    js = tmp_path / "m.json"
    js.write_text(json.dumps({"labels": {"up": {"a": "x:y", "b": "x:z"}}}))
    assert load_mapping(js) == ({"up": (["x:y"], ["x:z"])}, None)


@pytest.mark.parametrize(("name", "data", "message"), [
    ("m.toml", b"\xff\xfe[labels]\n", "is not UTF-8 text: byte 0xff at offset 0"),
    ("m.json", '{"labels": {"é": 1}}'.encode("latin-1"), "is not UTF-8 text: byte 0xe9"),
    ("m.json", b"[" * 100_000, "is not valid JSON: it nests too deeply"),
    ("m.toml", b"a = " + b"[" * 100_000, "is not valid TOML: it nests too deeply"),
    ("m.json", b'{"labels": ' + b"9" * 5000 + b"}", "a number of more than 4300 digits"),
    ("m.toml", b"[labels.up]\na = 'x:y'\nb = " + b"7" * 5000 + b"\n",
     "a number of more than 4300 digits"),
    ("m.toml", b"[labels.up]\na = 'x:y'\nb = {x = '" + b"z" * 5000 + b"'}\n",
     r"got \{'x': 'zzz+\.\.\. \(5009 characters\)$"),
], ids=["utf-16 toml", "latin-1 json", "deep json", "deep toml", "long int json",
        "long int toml", "long value"])
def test_unreadable_mapping_files_are_refused_in_one_line(tmp_path: Path, name: str,
                                                          data: bytes, message: str) -> None:
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(CheckError, match=message) as info:
        load_mapping(path)
    assert "\n" not in str(info.value) and len(str(info.value)) < 300


def test_a_byte_order_mark_is_fine(tmp_path: Path) -> None:
    path = tmp_path / "m.toml"
    path.write_bytes(b"\xef\xbb\xbf[labels.up]\na = 'x:y'\nb = 'x:z'\n")
    assert load_mapping(path) == ({"up": (["x:y"], ["x:z"])}, None)


@pytest.mark.parametrize(("name", "text", "message"), [
    ("m.yaml", "", "unknown suffix '.yaml'"),
    ("m.json", "{", "is not valid JSON"),
    ("m.toml", "labels = 1", "needs a table 'labels'"),
    ("m.toml", "[labels.up]\na = 'x:y'\n", "needs exactly the keys a and b"),
    ("m.toml", "[labels.up]\na = 'x:y'\nb = 3\n", "give an observation string"),
    ("m.toml", "equivalence = 'strong'\n[labels]\n", "equivalence 'strong' is unknown"),
    ("m.toml", "extra = 1\n[labels]\n", "unknown key 'extra'"),
])
def test_bad_mapping_files_are_refused(tmp_path: Path, name: str, text: str,
                                       message: str) -> None:
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(CheckError, match=message):
        load_mapping(path)
    with pytest.raises(CheckError, match="cannot read mapping file"):
        load_mapping(tmp_path / "missing.toml")


# -- the fetch-and-delivery missions (reduced by confluence) -------------------------------

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@functools.cache
def _missions() -> tuple[Graph, Graph, dict[str, tuple[list[str], list[str]]]]:
    sdf_file = load_graph_file(str(EXAMPLES / "fetch_delivery_sdf.py"))
    afg_file = load_graph_file(str(EXAMPLES / "fetch_delivery_afg.py"))
    mapping, _ = load_mapping(EXAMPLES / "fetch_delivery.toml")
    return sdf_file.graph("fetch_sdf"), afg_file.graph("fetch_afg"), mapping


def test_the_mission_graphs_are_trace_equivalent_and_not_branching_bisimilar() -> None:
    sdf_graph, afg_graph, mapping = _missions()
    same = check_equivalent(sdf_graph, afg_graph, mapping, equivalence="trace")
    assert same.holds, same.details
    reduction = same.details["reduction"]
    assert reduction["a"]["method"] == "tau-confluence"  # type: ignore[index]
    assert reduction["a"]["places"] == 189 and reduction["a"]["transitions"] == 159  # type: ignore[index]
    assert same.stats.states < 50_000
    other = check_equivalent(sdf_graph, afg_graph, mapping, equivalence="branching")
    assert other.violated and other.details["trace"] == ("go", "timeout")
    trace = other.trace
    assert trace is not None and trace.net.name == "fetch_sdf"
    assert tuple(fire_sequence(trace.net, trace.transitions)) == tuple(trace.final)
    assert other.details["a_transitions"][-1] == "control/delta[timeout][E]"  # type: ignore[index]


def test_the_timeout_bounds_the_whole_comparison() -> None:
    sdf_graph, afg_graph, mapping = _missions()
    for reduce in (False, True):
        started = time.monotonic()
        # (reduced, the comparison itself takes about 2 s on an idle machine)
        result = check_equivalent(sdf_graph, afg_graph, mapping, equivalence="trace",
                                  timeout=0.5, reduce=reduce)
        took = time.monotonic() - started
        assert result.inconclusive and "timeout" in (result.reason or "")
        # compiling both nets and the invariant proofs run outside the searches' clocks
        assert took < 0.5 + 8.0, took
