"""The view's server-side logic as functions over values, and the live run without a page."""

from __future__ import annotations

import json
import sys
import threading
import time
import urllib.error
import urllib.request

import numpy as np
import pytest

from petriflow.check import check_deadlock
from petriflow.compile import compile_graph
from petriflow.errors import CheckError, GraphError, GraphFileError
from petriflow.graph import load_graphs
from petriflow.sim import Pose
from tests.view.conftest import HERE, ROOT, require_view

require_view()

from petriflow.view import Session, ViewServer  # noqa: E402
from petriflow.view._state import (  # noqa: E402
    describe_graph,
    marking_view,
    message_view,
    parse_param,
    read_check_json,
    step_markings,
    subnet,
)

FIGURE = ROOT / "examples" / "figure_3_17.py"


@pytest.fixture(scope="module")
def pruned():
    (_, graph), = load_graphs(FIGURE)
    return graph, compile_graph(graph, colours=True, pruning={"relay": True})


def test_the_dead_marking_of_figure_3_17_in_graph_terms(pruned):
    _, net = pruned
    result = check_deadlock(net, progress=False)
    markings = step_markings(net, result.trace.transitions)
    assert len(markings) == 17 and markings[-1] == result.trace.final
    dead = marking_view(net, markings[-1])
    # every node holds its lock; camera and split wait for notifications that never come
    assert dead["nodes"] == {"camera": ["lock", "waiting"], "split": ["lock", "waiting"],
                             "relay": ["lock"], "join": ["lock"]}
    assert dead["connections"]["split.b->join.y"] == {"stage": "out", "colour": "B",
                                                      "notify": None}
    assert dead["connections"]["split.a->relay.x"]["notify"] == "notified"
    assert "relay.out->join.x" not in dead["connections"] or \
        dead["connections"]["relay.out->join.x"]["stage"] is None
    assert dead["waits"] == {"relay": ["split.a->relay.x"], "join": ["relay.out->join.x"]}
    # after step 10 the ⊥ waits at relay's input
    bottom = marking_view(net, markings[10])["connections"]["split.a->relay.x"]
    assert bottom["stage"] == "out" and bottom["colour"] == "⊥"


def test_describe_graph_gives_ports_contracts_and_parameter_widgets():
    (_, graph), = load_graphs(HERE / "param_graph.py")
    d = describe_graph(graph, {"level": {"gain": 2.0}})
    assert d["nodes"]["level"]["params"] == [{"name": "gain", "type": "float",
                                              "widget": "float", "default": 0.5,
                                              "value": 2.0}]
    (_, fig), = load_graphs(FIGURE)
    split = describe_graph(fig)["nodes"]["split"]
    assert {"name": "a", "kind": "output", "type": "int",
            "contract": ["emits=maybe"]} in split["ports"]
    edges = {c["id"]: c["edge"] for c in describe_graph(fig)["connections"]}
    assert edges["split.a->relay.x"] == "split->relay"


def test_subnet_of_a_connection_keeps_its_places_and_the_ends_it_touches(pruned):
    _, net = pruned
    part = subnet(net, "split.a->relay.x")
    elements = {p.element for p in part.places}
    assert "split.a->relay.x" in elements and elements <= {"split.a->relay.x", "split", "relay",
                                                           "split.a"}
    assert all(t.element == "split.a->relay.x" for t in part.transitions)
    with pytest.raises(GraphError, match=r"no node or connection .nowhere.*camera"):
        subnet(net, "nowhere")


def test_messages_as_the_page_draws_them():
    assert message_view(np.arange(500.0))["length"] == 500
    assert len(message_view(np.arange(500.0))["values"]) <= 200
    assert message_view(Pose(1.0, 2.0, 0.5)) == {"kind": "pose", "x": 1.0, "y": 2.0,
                                                 "theta": 0.5}
    assert message_view([float("inf"), 1.0])["values"] == [None, 1.0]
    assert message_view({"a": 1})["kind"] == "text"
    assert message_view(True) == {"kind": "bool", "value": True}


def test_parameter_values_from_the_widgets():
    assert parse_param(3, "float") == 3.0 and isinstance(parse_param(3, "float"), float)
    assert parse_param(True, "float") is True  # refused later by the type check
    assert parse_param('{"k": [1]}', "json") == {"k": [1]}
    with pytest.raises(GraphError, match="no JSON value"):
        parse_param("{", "json")


def test_reading_check_json_output():
    lines = "\n".join(json.dumps(r) for r in (
        {"net": "n", "property": "safe", "verdict": "holds", "trace": None},
        {"net": "n", "property": "deadlock", "verdict": "violated",
         "trace": ["a/ti", "relay/to[⊥:pruned]"]}))
    record = read_check_json(lines)
    assert record["property"] == "deadlock" and record["prune"] == ["relay"]
    with pytest.raises(CheckError, match=r"line 1 .* no JSON"):
        read_check_json("not json")
    with pytest.raises(CheckError, match="no record"):
        read_check_json("[1, 2]")


def test_a_session_refuses_a_file_that_is_no_graph():
    with pytest.raises(GraphFileError, match="is no graph file"):
        Session(ROOT / "README.md")


def test_live_run_start_pause_step_stop_and_params():
    session = Session(HERE / "param_graph.py")
    live = session.live
    try:
        assert live.step().state == "paused" and live.runtime.steps == 1
        assert live.start().state == "running"
        paused = live.pause()
        assert paused.state == "paused" and paused.data["steps"] > 1
        assert not any(t.name == "petriflow-view-run" for t in threading.enumerate())
        assert live.set_param("level", "gain", 3) == 3.0
        assert live.runtime.node("level").params["gain"] == 3.0
        with pytest.raises(GraphError, match="declared float"):
            live.set_param("level", "gain", "high")
        with pytest.raises(GraphError, match="no node 'nobody'"):
            live.set_param("nobody", "gain", 1.0)
        for _ in range(40):  # the message under way was made with the old gain
            live.step()
        tapped = live.tap("level.out->show.x")["messages"]
        assert tapped[0]["value"] == 0.5 and tapped[-1]["value"] == 3.0
        assert live.stop().state == "idle" and live.runtime is None
    finally:
        session.close()


def test_the_server_answers_json_errors_and_leaves_no_thread_or_port():
    before = set(threading.enumerate())
    server = ViewServer(Session(FIGURE), port=0)
    server.start()
    try:
        for path, body in (("api/graph/none", None), ("api/run/jump", b"{}"),
                           ("api/param", b"[1]"), ("api/proof/net?step=x", None),
                           ("api/proof/net?step=0", None)):
            request = urllib.request.Request(server.url + path, data=body,
                                             method="POST" if body else "GET")
            with pytest.raises(urllib.error.HTTPError) as answer:
                urllib.request.urlopen(request)
            assert answer.value.code in (400, 404)
            assert json.load(answer.value)["error"]
        urllib.request.urlopen(urllib.request.Request(server.url + "api/run/start", b"{}",
                                                      method="POST")).read()
    finally:
        server.stop()
    assert set(threading.enumerate()) <= before
    with pytest.raises(OSError):
        urllib.request.urlopen(server.url, timeout=2)


def test_a_message_carrying_a_pose_is_drawn_as_its_pose():
    from petriflow.messages import RobotState

    state = RobotState(time=0.0, pose=Pose(1.0, 2.0, 0.5), velocity=(0.0, 0.0), lift=0.0)
    shown = message_view(state)
    assert (shown["kind"], shown["x"], shown["y"]) == ("pose", 1.0, 2.0)
    assert shown["text"].startswith("RobotState(")


def test_a_laser_scan_is_drawn_as_its_ranges():
    from petriflow.messages import LaserScan

    scan = LaserScan(time=0.0, ranges=np.linspace(0.5, 3.0, 540),
                     angles=np.linspace(-2.0, 2.0, 540), pose=Pose())
    shown = message_view(scan)
    assert (shown["kind"], shown["field"], shown["length"]) == ("array", "ranges", 540)
    assert len(shown["values"]) <= 200 and shown["values"][0] == 0.5


def test_opening_a_python_file_without_a_graph_answers_a_json_error(tmp_path):
    (tmp_path / "plain.py").write_text("x = 1\n")
    (tmp_path / "broken.py").write_text("raise ValueError('boom')\n")
    server = ViewServer(Session(FIGURE), port=0)
    server.start()
    try:
        for name, says in (("plain.py", "defines no graph"), ("broken.py", "ValueError: boom")):
            request = urllib.request.Request(
                server.url + "api/open", method="POST",
                data=json.dumps({"path": str(tmp_path / name)}).encode())
            with pytest.raises(urllib.error.HTTPError) as answer:
                urllib.request.urlopen(request)
            assert says in json.load(answer.value)["error"]
        assert server.session.graph.name == "figure_3_17"  # the old graph is still shown
    finally:
        server.stop()


STUCK = '''
import threading
from petriflow import Graph, node
from tests.common_nodes import sink

RELEASE = threading.Event()


@node
def stuck() -> int:
    RELEASE.wait(30)
    return 1


graph = Graph("stuck")
graph.connect(graph.add(stuck, "stuck").out, graph.add(sink, "sink").x)
'''


def test_stopping_a_run_whose_handler_does_not_return_gives_up_after_a_grace(
        tmp_path, monkeypatch):
    from petriflow.view import _live

    monkeypatch.setattr(_live, "STOP_GRACE", 0.2)
    path = tmp_path / "stuck.py"
    path.write_text(STUCK)
    session = Session(path)
    try:
        session.live.start()
        time.sleep(0.2)  # the run thread is inside stuck's handler
        stopped = session.live.stop()
        assert stopped.state == "idle" and "did not return within 0.2 s" in stopped.data["error"]
    finally:
        # let the handler return, so that no thread outlives the test
        sys.modules[session.graph.nodes["stuck"].type.__module__].RELEASE.set()
        session.close()
