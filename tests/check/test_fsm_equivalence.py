"""FSM equivalence: an activity flow graph behaves as its state machine (SEMANTICS.md 9)."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from benchmarks import sdf40
from petriflow.check import TAU, Verdict
from petriflow.compile import FsmMapping, compile_graph, fsm_afg_mapping, fsm_to_afg
from petriflow.equiv import check_fsm_equivalence, fsm_lts
from petriflow.errors import CheckError
from petriflow.graph import FSM, Event, Graph, Node, Slot
from petriflow.nets import fire_sequence
from tests.properties.test_fsm_equivalence import Mutation, apply, mutated

FIXTURES = Path(__file__).parent / "fixtures"


def fixture(name: str) -> ModuleType:
    """A graph file of ``fixtures/``, imported under a name of its own."""
    spec = importlib.util.spec_from_file_location(f"fsm_fixture_{name}", FIXTURES / f"{name}.py")
    if spec is None or spec.loader is None:
        raise AssertionError(f"fixture {name} is missing")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# -- figure 7.3, built by hand ------------------------------------------------------------

class StateNode(Node):
    activity = "state"

    def process(self) -> None: ...


class V1(StateNode):
    s0 = Slot()
    e2 = Event(triggered_by="process", group="next")
    e3 = Event(triggered_by="process", group="next")


class V2(StateNode):
    s2 = Slot()
    s2b = Slot()
    e4 = Event(triggered_by="process", group="next")


class Vq(StateNode):
    s3 = Slot()
    s4 = Slot()
    s9 = Slot()


def fig73_fsm() -> FSM:
    fsm = Graph("fig73_spec").fsm("fig73", states=["s0", "S1", "S2", "Sq"], initial="s0")
    fsm.transition("s0", "S1", name="d0")
    fsm.transition("S1", "S2", name="d2")
    fsm.transition("S1", "Sq", name="d3")
    fsm.transition("S2", "Sq", name="d4")
    return fsm


E2, E3, E4 = "v1.e2->v2.s2", "v1.e3->vq.s3", "v2.e4->vq.s4"


def fig73(*, e2: str = "v2.s2", e2_active: bool = True, fork: str | None = None) -> Graph:
    """The AFG of figure 7.3; the keywords make the mutations of the tests below."""
    g = Graph("fig73", level="afg")
    init, v1, v2, vq = g.add_init("E1"), g.add(V1, "v1"), g.add(V2, "v2"), g.add(Vq, "vq")
    g.connect(init, v1.s0, active=True)
    g.connect(v1.e2, e2, active=e2_active)
    g.connect(v1.e3, vq.s3, active=True)
    g.connect(v2.e4, vq.s4, active=True)
    if fork is not None:
        g.connect(v1.e2, fork, active=True)
    return g


def fig73_mapping(e2: str = E2) -> FsmMapping:
    return FsmMapping({"s0": "*E1", "S1": "v1", "S2": "v2", "Sq": "vq"},
                      {"d0": "*E1->v1.s0", "d2": e2, "d3": E3, "d4": E4})


def test_fsm_lts_has_a_state_per_fsm_state_and_a_label_per_transition() -> None:
    lts = fsm_lts(fig73_fsm())
    assert lts.n_states == 4 and lts.initial == 0
    assert list(lts.transitions()) == [(0, "d0", 1), (1, "d2", 2), (1, "d3", 3), (2, "d4", 3)]


def test_figure_7_3_hand_built_afg_is_equivalent_to_its_fsm() -> None:
    for equivalence in ("branching", "weak", "trace"):
        full = check_fsm_equivalence(fig73_fsm(), fig73(), fig73_mapping(),
                                     equivalence=equivalence, reduce=False)
        assert full.verdict is Verdict.HOLDS, full.details
        assert full.property == "fsm-equivalence"
        assert full.stats.states > 1000
        reduced = check_fsm_equivalence(fig73_fsm(), fig73(), fig73_mapping(),
                                        equivalence=equivalence)
        assert reduced.verdict is Verdict.HOLDS
        assert reduced.stats.states < full.stats.states / 5
        assert reduced.stats.method.endswith("+reduced")
        assert not full.stats.method.endswith("+reduced")


def test_figure_7_3_translated_by_petriflow_is_proved_on_the_reduced_state_space() -> None:
    # about 0.7 million markings in full (benchmarks/bench_fsm_equivalence.py)
    result = check_fsm_equivalence(fig73_fsm(), fsm_to_afg(fig73_fsm()))
    assert result.holds and result.stats.states < 20_000


def test_figure_7_3_translated_literally_is_equivalent() -> None:
    # (petriflow's own translation adds a node for s0: proved above)
    fsm = fig73_fsm()
    literal = fsm_to_afg(fsm, literal=True)
    assert sorted(literal.nodes) == ["S1", "S2", "Sq"]  # s0 is the init port, as in 7.3
    assert check_fsm_equivalence(fsm, literal).holds


def test_a_node_that_forwards_activity_on_two_connections_is_caught() -> None:
    # v1's e2 also activates vq: both v2 and vq active after d2.  The labels alone agree
    # (vq has nowhere to go), so the activity invariant finds it.
    result = check_fsm_equivalence(fig73_fsm(), fig73(fork="vq.s9"), fig73_mapping())
    assert result.violated
    assert result.details["trace"] == ("d0", "d2")
    assert "2 elements hold activity" in str(result.details["invariant"])
    assert "v1.e2->vq.s9" in str(result.details["invariant"])
    assert result.trace is not None and result.trace.names[-1] == "v1.e2/fire[process][active]"
    assert result.details["fsm_trace"] == ["starts in s0", "takes d0: s0 -> S1",
                                           "takes d2: S1 -> S2"]


def test_a_missing_active_flag_is_caught_with_the_transition_the_graph_cannot_make() -> None:
    result = check_fsm_equivalence(fig73_fsm(), fig73(e2_active=False), fig73_mapping())
    assert result.violated
    assert (result.details["trace"], result.details["side"]) == (("d0", "d2"), "fsm")
    assert result.details["graph_offers"] == ["d3"]
    assert "can do d2 and graph 'fig73' cannot (it can do d3 instead)" in str(
        result.details["explanation"])


def test_a_transition_wired_to_the_wrong_state_is_caught() -> None:
    wrong = "v1.e2->vq.s9"
    result = check_fsm_equivalence(fig73_fsm(), fig73(e2="vq.s9"), fig73_mapping(wrong))
    assert result.violated
    assert result.details["trace"] == ("d0", "d2", "d4")
    assert result.details["side"] == "fsm"
    assert result.details["fsm_trace"][-1] == "takes d4: S2 -> Sq"
    # the graph's run, in graph terms, up to where it stops: it sent the activity to vq,
    # which has no transition to offer
    assert result.trace is not None and result.trace.names[-1] == "v1.e2/fire[process][active]"
    assert result.details["graph_offers"] == []


def test_wiring_to_another_slot_of_the_right_node_changes_nothing() -> None:
    moved = "v1.e2->v2.s2b"
    assert check_fsm_equivalence(fig73_fsm(), fig73(e2="v2.s2b"), fig73_mapping(moved)).holds


# -- the literal construction and petriflow's own -------------------------------------------

def two_way() -> FSM:
    """``s0`` has two outgoing transitions and is re-entered (SEMANTICS.md section 9)."""
    fsm = Graph("two_way_spec").fsm("two_way", states=["s0", "a", "b"], initial="s0")
    fsm.transition("s0", "a")
    fsm.transition("s0", "b")
    fsm.transition("a", "b")
    return fsm


def test_the_literal_construction_is_refuted_when_s0_has_two_outgoing_transitions() -> None:
    fsm = two_way()
    result = check_fsm_equivalence(fsm, fsm_to_afg(fsm, literal=True))
    assert result.violated
    # *init activates both successors at once: one step observed as both transitions
    assert result.details["trace"] == ("s0->a",) and result.details["side"] == "fsm"
    assert result.details["graph_offers"] == ["s0->a & s0->b"]
    trace = check_fsm_equivalence(fsm, fsm_to_afg(fsm, literal=True), equivalence="trace")
    assert trace.violated


def test_petriflows_translation_is_proved_on_the_same_fsm() -> None:
    fsm = two_way()
    for equivalence in ("branching", "trace"):
        assert check_fsm_equivalence(fsm, fsm_to_afg(fsm), equivalence=equivalence).holds


def test_the_literal_construction_refuses_an_fsm_that_re_enters_s0() -> None:
    fsm = Graph("loop_spec").fsm("loop", states=["s0", "a"], initial="s0")
    fsm.transition("s0", "a")
    fsm.transition("a", "s0", name="back")
    with pytest.raises(Exception, match="re-enters the initial state 's0'"):
        fsm_to_afg(fsm, literal=True)
    assert check_fsm_equivalence(fsm, fsm_to_afg(fsm)).holds


def test_a_graph_with_its_own_fsm_is_compared_through_the_fsm_firings() -> None:
    blinker = fixture("blinker_fsm")
    # the timer decides tick or broken before the FSM sees it: trace equivalent only
    assert check_fsm_equivalence(blinker.ctl, blinker.blinker, equivalence="trace").holds
    branching = check_fsm_equivalence(blinker.ctl, blinker.blinker)
    assert branching.violated and branching.details["trace"] == ("switch_on", "switch_off")
    assert "the game" in str(branching.details["explanation"])


# -- the fetch-cube sub-machine of figure 4.10 ---------------------------------------------

def test_fetch_cube_translates_to_a_node_per_state_and_a_connection_per_transition() -> None:
    fetch = fixture("fetch_cube_fsm")
    mapping = fsm_afg_mapping(fetch.fsm)
    assert len(fetch.graph.nodes) == 9 and len(fetch.graph.connections) == 12
    assert mapping.states["go to free filling station"] == "go_to_free_filling_station"
    assert mapping.transitions["did not get a cube"] == (
        "evaluate_cube.e_did_not_get_a_cube->go_to_free_filling_station.s_did_not_get_a_cube")
    assert all(c.active for c in fetch.graph.connections)
    # nine concurrently cycling state nodes: some 10^10 markings in full, where a budget
    # must give an honest "inconclusive"
    full = check_fsm_equivalence(fetch.fsm, fetch.graph, max_states=20_000, reduce=False)
    assert full.verdict is Verdict.INCONCLUSIVE and "20000" in str(full.reason)


def test_fetch_cube_is_proved_on_the_reduced_state_space() -> None:
    fetch = fixture("fetch_cube_fsm")
    for equivalence in ("branching", "trace"):
        result = check_fsm_equivalence(fetch.fsm, fetch.graph, equivalence=equivalence)
        assert result.holds, result.details
        assert result.stats.states < 5_000


def test_a_mutation_of_fetch_cube_is_caught_on_the_reduced_state_space() -> None:
    # "no target found" wired back to "drive to wall" instead of to the start
    fetch = fixture("fetch_cube_fsm")
    mapping = fsm_afg_mapping(fetch.fsm)
    wrong = mapping.transitions["no target found"]
    g = Graph(fetch.graph.name, level="afg")
    g.add_init("init")
    for k, inst in fetch.graph.nodes.items():
        g.add(inst.type, k)  # type: ignore[arg-type]
    transitions = dict(mapping.transitions)
    for c in fetch.graph.connections:
        dst = "drive_to_wall.s_positioned" if c.id == wrong else c.dst.label
        made = g.connect(c.src.label, dst, active=True)
        transitions = {t: made.id if conn == c.id else conn for t, conn in transitions.items()}
    result = check_fsm_equivalence(fetch.fsm, g, FsmMapping(mapping.states, transitions))
    assert result.violated and result.stats.states < 5_000
    # after the wrong transition the FSM is back at the start, the graph at the wall
    assert result.details["trace"] == ("at target", "no target found", "at target")
    assert result.details["side"] == "fsm"
    assert "it can do at wall or error or timeout instead" in result.details["explanation"]


# -- refusals ----------------------------------------------------------------------------

def test_a_mapping_must_cover_the_fsm_and_name_parts_of_the_graph() -> None:
    fsm, graph = fig73_fsm(), fig73()
    lacking = FsmMapping({"s0": "*E1", "S1": "v1", "S2": "v2"}, fig73_mapping().transitions)
    with pytest.raises(CheckError, match="lacks state 'Sq'"):
        check_fsm_equivalence(fsm, graph, lacking)
    nowhere = FsmMapping({**fig73_mapping().states, "Sq": "vx"}, fig73_mapping().transitions)
    with pytest.raises(CheckError, match="'vx', which is neither a node nor an init port"):
        check_fsm_equivalence(fsm, graph, nowhere)
    with pytest.raises(CheckError, match=r"connection 'v1\.e2->vq\.s4', which graph"):
        check_fsm_equivalence(fsm, graph, fig73_mapping("v1.e2->vq.s4"))
    with pytest.raises(CheckError, match="equivalence 'strong' is unknown"):
        check_fsm_equivalence(fsm, graph, equivalence="strong")  # type: ignore[arg-type]


def test_transition_names_that_cannot_be_labels_are_refused() -> None:
    fsm = Graph("spec").fsm("m", states=["a", "b"], initial="a")
    fsm.transition("a", "b", name="tau")
    with pytest.raises(CheckError, match="transition 'tau' cannot be a label"):
        check_fsm_equivalence(fsm, fsm_to_afg(fsm))


def test_an_sdf_graph_without_that_fsm_is_refused() -> None:
    with pytest.raises(CheckError, match="is not one of its FSMs"):
        check_fsm_equivalence(fig73_fsm(), Graph("other"))


def test_tau_is_never_an_fsm_label_in_the_evidence() -> None:
    fsm = two_way()
    result = check_fsm_equivalence(fsm, fsm_to_afg(fsm, literal=True), equivalence="weak")
    assert result.violated and TAU not in result.details["trace"]  # type: ignore[operator]


# -- the reduction changes no verdict ------------------------------------------------------

def _same_verdicts(fsm: FSM, graph: Graph, mapping: FsmMapping | None = None) -> None:
    """Reduced and unreduced checks agree on all three equivalences, and a trace the
    reduced one shows fires on the original net."""
    for equivalence in ("branching", "weak", "trace"):
        full = check_fsm_equivalence(fsm, graph, mapping, equivalence=equivalence,
                                     reduce=False, max_states=20_000)
        assume(not full.inconclusive)
        reduced = check_fsm_equivalence(fsm, graph, mapping, equivalence=equivalence)
        assert reduced.verdict is full.verdict, (equivalence, reduced.details, full.details)
        assert reduced.stats.states <= full.stats.states
        if reduced.violated:
            assert reduced.trace is not None
            net = compile_graph(graph, colours=True)
            assert tuple(fire_sequence(net, reduced.trace.transitions)) == tuple(
                reduced.trace.final)


@settings(max_examples=10, deadline=None)
@given(mutated())
def test_a_random_fsm_mutation_gets_the_same_verdict_reduced_and_not(
        case: tuple[FSM, Mutation]) -> None:
    fsm, mutation = case
    graph, mapping = apply(fsm, mutation)
    _same_verdicts(fsm, graph, mapping)


@settings(max_examples=6, deadline=None)
@given(st.integers(3, 5), st.integers(0, 10_000), st.integers(0, 1))
def test_a_random_sdf_graph_gets_the_same_verdict_reduced_and_not(nodes: int, seed: int,
                                                                   maybe: int) -> None:
    # the generator of benchmarks/sdf40.py, small enough for the unreduced search
    graph = sdf40.build(nodes, seed, n_events=1, n_maybe=maybe)
    _same_verdicts(graph.fsms["mode"], graph)
