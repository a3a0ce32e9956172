"""The split of a graph's net into parts: the same net, every element in one part."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from petriflow.check import check_deadlock
from petriflow.compile import compile_graph
from petriflow.deploy import dataflow_yaml, partition, parts_template
from petriflow.errors import DeployError
from petriflow.graph import load_graph_file

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parents[1] / "examples"


def _graph(path: Path):
    return load_graph_file(path).graph()


def _net_shape(net):
    return ([(p.name, p.role, p.element) for p in net.places],
            [(t.name, net.pre[t_i], net.post[t_i], net.read[t_i])
             for t_i, t in enumerate(net.transitions)], net.initial)


@pytest.mark.parametrize("parts", [
    {"a": ["source", "double"], "b": ["as_array", "sink"]},
    {"a": ["source"], "b": ["double", "as_array"], "c": ["sink"]},
    {"solo": ["source", "double", "as_array", "sink"]},
])
def test_a_split_changes_no_place_or_transition(parts):
    graph = _graph(HERE / "chain_graph.py")
    whole = compile_graph(graph, colours=True)
    split = partition(graph, parts)
    assert _net_shape(split.net) == _net_shape(whole)
    # every transition and place in exactly one part, and each part's share is whole nodes
    assert len(split.transition_part) == len(whole.transitions)
    assert set(split.transition_part) == set(parts)
    for p, owner in enumerate(split.place_part):
        takers = {split.transition_part[t] for t in (*whole.consumers[p], *whole.readers[p])}
        assert takers <= {owner}
    # the proof of the split graph is the proof of the graph: the same net
    assert check_deadlock(split.net).verdict == check_deadlock(whole).verdict
    assert check_deadlock(whole).verdict.name == "HOLDS"


def test_links_carry_the_buffer_forward_and_the_notification_back():
    graph = _graph(HERE / "chain_graph.py")
    split = partition(graph, {"a": ["source"], "b": ["double", "as_array"], "c": ["sink"]})
    assert [(k.connection, k.direction, k.source, k.target) for k in split.links] == [
        ("source.out->double.x", "forward", "a", "b"),
        ("source.out->double.x", "back", "b", "a"),
        ("as_array.out->sink.x", "forward", "b", "c"),
        ("as_array.out->sink.x", "back", "c", "b"),
    ]
    assert split.links[0].places == ("source.out->double.x/buf[B]",)
    assert split.links[1].places == ("source.out->double.x/nback",)


def test_an_activity_graph_splits_with_its_colour_variants():
    sys.path.insert(0, str(EXAMPLES))
    try:
        graph = _graph(EXAMPLES / "pipeline.py")
    finally:
        sys.path.remove(str(EXAMPLES))
    split = partition(graph, {"left": ["camera", "odometry", "undistort", "detect", "track"],
                              "right": ["follow", "logger"]})
    forward = [k for k in split.links if k.connection == "track.track->follow.track"
               and k.direction == "forward"]
    # the message, ⊥, and the message carrying the activity (+1) all cross
    assert {p.rsplit("/", 1)[1] for p in forward[0].places} == {"buf[B]", "buf[B+]", "buf[⊥]"}
    events = [k for k in split.links if k.connection == "track.lost->logger.lost"]
    assert [k.direction for k in events] == ["forward", "back"]
    assert _net_shape(split.net) == _net_shape(compile_graph(graph, colours=True))


@pytest.mark.parametrize(("parts", "message"), [
    ({"a": ["source"], "b": ["double", "as_array"]}, "node 'sink' is in no part"),
    ({"a": ["source", "double"], "b": ["double", "as_array", "sink"]},
     "node 'double' is in two parts"),
    ({"a": ["source", "nope", "double", "as_array", "sink"]}, "does not have"),
    ({"9x": ["source", "double", "as_array", "sink"]}, "part name '9x' is not allowed"),
    ({}, "the parts map is empty"),
])
def test_a_bad_parts_map_is_refused_naming_the_node(parts, message):
    with pytest.raises(DeployError, match=message):
        partition(_graph(HERE / "chain_graph.py"), parts)


def test_the_template_names_every_node_once():
    graph = _graph(HERE / "chain_graph.py")
    text = parts_template(graph)
    import tomllib

    table = tomllib.loads(text)
    assert sorted(n for ns in table.values() for n in ns) == sorted(graph.nodes)
    partition(graph, table)


def test_the_dataflow_never_drops_and_never_restarts():
    graph = _graph(HERE / "chain_graph.py")
    parts = {"a": ["source"], "b": ["double", "as_array"], "c": ["sink"]}
    text = dataflow_yaml(partition(graph, parts), HERE / "chain_graph.py", parts=parts,
                         base=HERE, python="python3")
    assert "drop_oldest" not in text
    data_inputs = [line for line in text.splitlines() if "queue_size: 1," in line]
    assert len(data_inputs) == 4
    assert all("queue_policy: backpressure" in line for line in data_inputs)
    assert text.count("restart_policy: never") == 3
    yaml = pytest.importorskip("yaml", reason="PyYAML is not installed (it comes with the "
                               "dora extra: pip install -e '.[dora]')")
    doc = yaml.safe_load(text)
    assert [n["id"] for n in doc["nodes"]] == ["a", "b", "c"]
