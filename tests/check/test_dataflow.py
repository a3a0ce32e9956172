"""The checker on compiled dataflow graphs: fork-join pipelines, figure 3.17, the examples.

What the checker must do on nets the compiler makes: prove fork-join pipelines
deadlock-free with few states under stubborn sets (the branches are independent), refute
the forced pruning of figure 3.17 with the shortest trace, and tell every step and every
marking of a compiled net in graph terms.
"""

from __future__ import annotations

import importlib.util
import random
from pathlib import Path
from types import ModuleType

import pytest

from petriflow.check import (
    Trace,
    check_deadlock,
    explain_marking,
    explain_trace,
    explore,
    find_deadlock_por,
    prove_deadlock_free,
)
from petriflow.compile import compile_graph
from petriflow.graph import Event, Graph, Node, Slot, load_graphs
from petriflow.nets import Net, enabled, fire

REPO = Path(__file__).resolve().parents[2]


def _forkjoin() -> ModuleType:
    spec = importlib.util.spec_from_file_location("forkjoin", REPO / "benchmarks" / "forkjoin.py")
    if spec is None or spec.loader is None:
        raise AssertionError("benchmarks/forkjoin.py cannot be imported")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


FJ = _forkjoin()


def example(name: str, pruning: bool | dict[str, bool] = True) -> Net:
    (_, graph), = load_graphs(REPO / "examples" / f"{name}.py")
    return compile_graph(graph, colours=True, pruning=pruning)


def forced_317() -> Net:
    return example("figure_3_17", pruning={"relay": True})


# -- fork-join pipelines ------------------------------------------------------------------

@pytest.mark.parametrize("width", [1, 2, 3, 4])
def test_forkjoin_is_deadlock_free_and_safe_in_full(width: int) -> None:
    space = explore(FJ.forkjoin(width), progress=False)
    assert space.complete and space.safe and space.deadlocks == 0


def test_forkjoin_state_space_grows_exponentially_with_the_width() -> None:
    states = [explore(FJ.forkjoin(w), progress=False).states for w in (2, 3, 4)]
    assert states[0] * 5 < states[1] and states[1] * 5 < states[2]


def test_stubborn_sets_follow_one_interleaving_of_the_branches() -> None:
    reduced = {w: find_deadlock_por(FJ.forkjoin(w)) for w in (4, 8, 16)}
    assert all(r.holds for r in reduced.values())
    assert reduced[4].stats.states < explore(FJ.forkjoin(4), progress=False).states / 20
    # linear in the width, where the full space is exponential
    for w, r in reduced.items():
        assert r.stats.states <= 20 * w + 50, (w, r.stats.states)


def test_width_16_is_proved_deadlock_free_by_stubborn_sets_and_structurally() -> None:
    net = FJ.forkjoin(16)
    result = check_deadlock(net, por=True, progress=False)
    # The depth-first probe along stubborn sets covers the reduced space at once.
    assert result.holds and result.stats.method == "dfs+por"
    assert find_deadlock_por(net).holds
    proof = prove_deadlock_free(net)
    assert proof is not None and proof.holds


def test_forkjoin_at_the_colour_level_matches_the_flow_level() -> None:
    # Every stage always emits, so no ⊥ variant is reachable: the same state space.
    flow = explore(FJ.forkjoin(3), progress=False)
    colour = explore(compile_graph(FJ.forkjoin_graph(3), colours=True), progress=False)
    assert (flow.states, flow.edges) == (colour.states, colour.edges)


def test_forkjoin_refuses_an_empty_shape() -> None:
    with pytest.raises(ValueError, match="width=0"):
        FJ.forkjoin_graph(0)


# -- figure 3.17 --------------------------------------------------------------------------

def test_figure_3_17_is_deadlock_free_as_the_analysis_compiles_it() -> None:
    net = example("figure_3_17")
    assert not any(t.name.startswith("relay/to[⊥:pruned]") for t in net.transitions)
    assert check_deadlock(net, por=False, progress=False).holds
    assert find_deadlock_por(net).holds


def test_figure_3_17_forced_pruning_deadlocks_in_every_search() -> None:
    net = forced_317()
    full = check_deadlock(net, por=False, progress=False)
    with_por = check_deadlock(net, por=True, progress=False)
    reduced = find_deadlock_por(net)
    assert full.violated and with_por.violated and reduced.violated
    assert full.trace is not None and with_por.trace is not None
    assert full.trace.names == with_por.trace.names  # the shortest, whichever search found it
    assert "relay/to[⊥:pruned]" in full.trace.names
    assert "split/to[B:⊥,B]" in full.trace.names
    assert enabled(net, full.trace.final) == ()


def test_figure_3_17_dead_marking_says_who_waits_for_what() -> None:
    net = forced_317()
    trace = check_deadlock(net, progress=False).trace
    assert trace is not None
    lines = explain_marking(net, trace.final)
    assert "node join holds its lock and waits for input on relay.out->join.x" in lines
    assert "node split waits for notifications from join" in lines
    steps = explain_trace(trace)
    assert "11. relay took ⊥ on x and skips processing  (relay/ti[⊥])" in steps
    assert ("6. split processed, sending ⊥ on a, B on b  (split/to[B:⊥,B])") in steps


# -- traces in graph terms on compiled nets -----------------------------------------------

class Detector(Node):
    found = Event(triggered_by="process")
    lost = Event(triggered_by="process")

    def process(self): ...


class Motor(Node):
    s = Slot()


def mission() -> Graph:
    g = Graph("mission")
    det, motor = g.add(Detector, "det"), g.add(Motor, "motor")
    fsm = g.fsm("ctl", states=["search", "drive", "done"], initial="search", final=["done"])
    fsm.transition("search", "drive", on=det.found)
    fsm.transition("drive", "search", on=det.lost)
    fsm.transition("drive", "done", on=det.found, name="arrive")
    fsm.on_entry("drive", motor.s)
    return g


def _nets() -> dict[str, Net]:
    nets = {}
    for name in ("pipeline", "hybrid", "figure_3_17"):
        (_, graph), = load_graphs(REPO / "examples" / f"{name}.py")
        nets[f"{name}-flow"] = compile_graph(graph)
        nets[name] = compile_graph(graph, colours=True)
    nets["figure_3_17-forced"] = forced_317()
    nets["mission"] = compile_graph(mission(), colours=True)
    nets["forkjoin"] = FJ.forkjoin(2, 2)
    return nets


@pytest.mark.parametrize("name", list(_nets()))
def test_random_walks_read_in_graph_terms(name: str) -> None:
    net = _nets()[name]
    rng = random.Random(name)
    for _ in range(8):
        marking, steps = net.initial, []
        for _ in range(60):
            choices = enabled(net, marking)
            if not choices:
                break
            t = rng.choice(choices)
            steps.append(net.transition_index[t.name])
            marking = fire(net, marking, t)
            unexplained = [line for line in explain_marking(net, marking)
                           if line.startswith("place ")]
            assert unexplained == [], unexplained
        told = explain_trace(Trace(net, tuple(steps), marking))
        assert not [line for line in told if line.endswith(" fired")]


def test_fsm_steps_and_states_are_told() -> None:
    net = compile_graph(mission(), colours=True)
    names = ["det/ti", "det.found/fire[process]"]
    found = "det.found->ctl.det_found"
    names += [f"{found}/i[E]", f"{found}/o[E]", "ctl/delta[search->drive][E]"]
    marking = net.initial
    for n in names:
        marking = fire(net, marking, n)
    steps = tuple(net.transition_index[n] for n in names)
    told = explain_trace(Trace(net, steps, marking))
    assert told[-1] == ("5. FSM ctl went from search to drive on event det.found [E]  "
                        "(ctl/delta[search->drive][E])")
    assert "FSM ctl is in state drive" in explain_marking(net, marking)
    arrive = next(t for t in net.transitions if t.name.startswith("ctl/delta[arrive]"))
    line = explain_trace(Trace(net, (net.transition_index[arrive.name],), net.initial))[0]
    assert line.startswith("1. FSM ctl went from drive to done on event det.found (arrive)")


def test_a_sub_graph_relay_and_activity_are_told() -> None:
    net = example("pipeline")
    lines = explain_marking(net, net.initial)
    assert "node track holds its lock and waits for input on detect.mask->track.mask, " \
           "odometry.out->track.pose; is active" in lines
    marking = net.initial
    for name in ("camera/ti", "camera/to[B:B]", "camera.out->undistort.image/i[B]",
                 "camera.out->undistort.image/o[B]", "undistort/ti[B]", "undistort/to[B:B]",
                 "undistort.out->detect.frame/i[B]", "undistort.out->detect.frame/o[B]",
                 "detect/ti[B]"):
        marking = fire(net, marking, name)
    assert ("node detect runs its sub-graph, which has not yet delivered on "
            "detect:threshold.mask->detect:*mask") in explain_marking(net, marking)
    assert "node undistort waits for notifications from detect" in explain_marking(net, marking)


class StateNode(Node):
    activity = "state"
    s0 = Slot()

    def process(self): ...


def test_a_graph_event_port_and_activity_changes_are_told() -> None:
    g = Graph("start", level="afg")
    init, v = g.add_init("E1"), g.add(StateNode, "v")
    g.connect(init, v.s0, active=True)
    net = compile_graph(g, colours=True)
    names = ["*E1/fire", "*E1->v.s0/i[E+]", "*E1->v.s0/o[E+]"]
    marking = net.initial
    for n in names:
        marking = fire(net, marking, n)
    told = explain_trace(Trace(net, tuple(net.transition_index[n] for n in names), marking))
    assert told[0] == "1. the environment raised graph event *E1  (*E1/fire)"
    assert "connection *E1->v.s0 delivered E+; it waits at v.s0" in explain_marking(net, marking)
