from __future__ import annotations

from typing import Any

import pytest

from petriflow.errors import GraphError
from petriflow.graph import (
    Event,
    Graph,
    GraphPort,
    Input,
    Node,
    Output,
    Slot,
    find_sync_cycle,
    node,
)


class Pose:
    pass


class Path:
    pass


class PathPlanner(Node):
    goal = Input(Pose)
    path = Output(Path, emits="maybe")
    no_path = Event(triggered_by="process")

    def process(self, goal): ...


class PathFollower(Node):
    path = Input(Path)
    stop = Slot()

    def process(self, path): ...


@node
def goal_source() -> Pose: ...


def _patsy() -> Graph:
    g = Graph("patsy", level="afg")
    src = g.add(goal_source, "goals")
    planner = g.add(PathPlanner, "planner", active=True)
    follower = g.add(PathFollower, "follower")
    g.connect(src.out, planner.goal)
    g.connect(planner.path, follower.path, active=True)
    g.connect(planner.no_path, follower.stop)
    return g


def test_the_design_sketch_builds() -> None:
    g = _patsy()
    assert list(g.nodes) == ["goals", "planner", "follower"]
    assert [c.id for c in g.connections] == [
        "goals.out->planner.goal", "planner.path->follower.path",
        "planner.no_path->follower.stop"]
    assert g.nodes["planner"].active and not g.nodes["follower"].active
    assert [c.active for c in g.connections] == [False, True, False]


def test_reprs_read_like_the_calls() -> None:
    g = _patsy()
    assert repr(g) == "Graph('patsy', level='afg')"
    assert repr(g.handle("planner")) == "patsy.add(PathPlanner, 'planner', active=True)"
    assert repr(g.handle("planner").path) == "planner.path"
    assert repr(g.connections[1]) == "connect(planner.path, follower.path, active=True)"
    assert repr(g.connections[0]) == "connect(goals.out, planner.goal)"


def test_handles_give_ports_by_attribute_and_by_item() -> None:
    g = _patsy()
    h = g.handle("follower")
    assert h.path == h["path"] == g.port("follower", "path")
    assert (h.stop.kind, h.stop.type) == ("slot", Any)
    with pytest.raises(AttributeError):
        h._private  # noqa: B018
    with pytest.raises(GraphError, match="no node 'nobody'"):
        g.handle("nobody")


def test_connect_takes_strings_too() -> None:
    g = Graph("g")
    g.add(goal_source, "a")
    g.add(PathPlanner, "b")
    assert g.connect("a.out", "b.goal").id == "a.out->b.goal"


def test_hybrid_connections_at_hfg() -> None:
    g = Graph("h", level="hfg")
    p, f = g.add(PathPlanner, "p"), g.add(PathFollower, "f")
    c1 = g.connect(p.path, f.stop)
    c2 = g.connect(p.no_path, f.path)
    assert c1.is_hybrid and c2.is_hybrid
    assert not g.connect(g.add(goal_source, "s").out, p.goal).is_hybrid


def test_graph_ports_act_inside_as_their_complement() -> None:
    g = Graph("sub", level="afg")
    ports = [g.add_input("goal", Pose), g.add_output("path", Path), g.add_slot("stop"),
             g.add_event("failed"), g.add_init()]
    assert [(p.label, p.kind) for p in ports] == [
        ("*goal", "output"), ("*path", "input"), ("*stop", "event"), ("*failed", "slot"),
        ("*init", "event")]
    assert [repr(p) for p in g.ports.values()] == [
        "add_input('goal', Pose)", "add_output('path', Path)", "add_slot('stop')",
        "add_event('failed')", "add_init('init')"]
    assert g.ports["init"] == GraphPort("init", "*E", Any, init=True)


def test_a_subgraph_shows_its_ports_as_a_node() -> None:
    sub = Graph("planning", level="hfg")
    goal, path = sub.add_input("goal", Pose), sub.add_output("path", Path)
    stop, failed = sub.add_slot("stop"), sub.add_event("failed")
    p = sub.add(PathPlanner, "p")
    sub.connect(goal, p.goal)
    sub.connect(p.path, path)
    sub.connect(p.no_path, failed)
    g = Graph("top", level="hfg")
    v = g.add(sub, "plan")
    spec = g.nodes["plan"].spec
    assert [(q.name, q.kind) for q in spec.ports()] == [
        ("goal", "input"), ("path", "output"), ("stop", "slot"), ("failed", "event")]
    assert v.goal.type is Pose and g.nodes["plan"].is_subgraph
    assert repr(g.handle("plan")) == "top.add(planning, 'plan')"
    assert stop.kind == "event"


def test_an_iterating_subgraph_takes_and_gives_lists() -> None:
    sub = Graph("each", level="hfg")
    x, y = sub.add_input("x", Pose), sub.add_output("y", Path)
    p = sub.add(PathPlanner, "p")
    sub.connect(x, p.goal)
    sub.connect(p.path, y)
    g = Graph("top", level="hfg")
    v = g.add(sub, "each", iterate=True)
    assert (v.x.type, v.y.type) == (list[Pose], list[Path])

    class Many(Node):
        poses = Output(list[Pose])

        def process(self): ...

    g.connect(g.add(Many, "many").poses, v.x)
    with pytest.raises(GraphError, match="type-mismatch"):
        g.connect(g.add(goal_source, "one").out, g.add(sub, "each2", iterate=True).x)


def test_find_sync_cycle_names_the_ports() -> None:
    g = Graph("g")
    g.add(goal_source, "s")
    assert find_sync_cycle(g) is None
    p = g.add(PathPlanner, "p")

    class Back(Node):
        path = Input(Path)
        pose = Output(Pose)

        def process(self, path): ...

    b = g.add(Back, "b")
    g.connect(p.path, b.path)
    extra = g.connections[0].__class__(b.pose, p.goal)
    assert find_sync_cycle(g, extra=extra) == ["b.path", "b.pose", "p.goal", "p.path",
                                               "b.path"]


def test_levels_order() -> None:
    g = Graph("g", level="hfg")
    assert g.at_least("sdf+") and g.at_least("hfg") and not g.at_least("afg")
    with pytest.raises(GraphError, match="levels are: sdf\\+, hfg, afg"):
        Graph("g", level="xyz")  # type: ignore[arg-type]
