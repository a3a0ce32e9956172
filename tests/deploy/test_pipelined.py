"""A pipelined graph (SEMANTICS.md section 11) deployed in parts: the same cut as an
unpipelined one (a pipelined ``c/nin`` is made and taken by the target's part), every
message delivered in order, and the parts' joined record a run of the pipelined net."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import threading
from typing import ClassVar

import pytest

from petriflow.compile import compile_graph, pipelined_connections
from petriflow.deploy import join_records, partition
from petriflow.deploy._part import run_part
from petriflow.errors import DeployError, ReplayError
from petriflow.graph import Graph, Input, Node, Output, load_graph_file, node
from petriflow.nets import Net
from petriflow.runtime import load_record, replay
from tests.conftest import REPO_ROOT
from tests.deploy.conftest import HERE, deploy, requires_dora
from tests.deploy.fake_dora import Bus

PIPELINED = HERE / "pipelined_chain.py"


class Count(Node):
    """Publish 0, 1, 2, ... as fast as it is notified."""

    out = Output(int)

    def __init__(self, **params):
        super().__init__(**params)
        self.n = -1

    def process(self):
        self.n += 1
        return self.n


@node
def plus_one(x: int) -> int:
    return x + 1


class Keep(Node):
    """A sink that keeps what it got."""

    x = Input(int)
    got: ClassVar[list[int]] = []

    def process(self, x):
        Keep.got.append(x)


def _chain(stages: int, pipelined: bool = True) -> Graph:
    graph = Graph("piped", pipelined=pipelined)
    prev = graph.add(Count, "src").out
    for i in range(stages):
        s = graph.add(plus_one, f"s{i}")
        graph.connect(prev, s.x)
        prev = s.out
    graph.connect(prev, graph.add(Keep, "sink").x)
    return graph


def test_a_pipelined_net_is_cut_as_an_unpipelined_one():
    piped = _chain(3)
    plain = _chain(3, pipelined=False)
    parts = {n: [n] for n in piped.nodes}
    split, unsplit = partition(piped, parts), partition(plain, parts)
    assert pipelined_connections(split.net) == {c.id for c in piped.connections}
    assert not pipelined_connections(unsplit.net)
    assert [(k.connection, k.direction, k.places) for k in split.links] == \
        [(k.connection, k.direction, k.places) for k in unsplit.links]
    # the notification a pipelined target makes at once stays in its own part
    for c in piped.connections:
        p = split.net.place_index[f"{c.id}/nin"]
        assert split.place_part[p] == split.node_part[c.id.split("->")[1].split(".")[0]]
        assert {split.transition_part[t] for t in split.net.producers[p]} == \
            {split.place_part[p]}


def test_a_pipelined_chain_in_parts_delivers_in_order_and_its_record_replays(tmp_path):
    graph = _chain(3)
    parts = {n: [n] for n in graph.nodes}
    split = partition(graph, parts)
    bus = Bus(split)
    Keep.got = []
    outcomes, errors = {}, []

    def run(part, **limits):
        try:
            outcomes[part] = run_part(graph, split, part, node=bus.node(part),
                                      record=tmp_path / f"{part}.json", **limits)
        except BaseException as error:
            errors.append(error)
            raise

    others = [threading.Thread(target=run, args=(p,)) for p in parts if p != "sink"]
    for t in others:
        t.start()
    run("sink", steps=400)
    for t in others:
        t.join(timeout=30)
    assert not errors and not any(t.is_alive() for t in others)
    assert outcomes["sink"].reason == "steps"
    # 0, 1, 2 ... each plus 3: every message, in order, none lost or doubled
    assert len(Keep.got) >= 20
    assert Keep.got == [n + 3 for n in range(len(Keep.got))]
    net = compile_graph(graph, colours=True)
    joined = join_records(net, {p: load_record(tmp_path / f"{p}.json") for p in parts})
    replay(net, joined)
    assert len(joined.firings) == sum(o.firings for o in outcomes.values())
    # the parts ran the pipelined net: a stage notified its input when it took the
    # message, which the unpipelined net of the same graph does not allow
    with pytest.raises(ReplayError):
        replay(compile_graph(_chain(3, pipelined=False), colours=True), joined)


@requires_dora
def test_a_pipelined_chain_under_dora_run_delivers_in_order_and_replays(tmp_path, dora_run):
    assert pipelined_connections(compile_graph(load_graph_file(PIPELINED).graph()))
    out = tmp_path / "sink.txt"
    dataflow = deploy(PIPELINED, 'head = ["source"]\nmiddle = ["double"]\n'
                      'tail = ["as_array", "sink"]\n', tmp_path, "--steps", "3000",
                      "--env", f"PETRIFLOW_TEST_OUT={out}")
    dora_run.start(dataflow)
    assert dora_run.wait(timeout=120) == 0, dora_run.output()[-3000:]
    rows = [line.split() for line in out.read_text().splitlines()]
    values = [float(r[0]) for r in rows]
    assert len(values) > 20
    assert values == [2.0 * n for n in range(len(values))]
    assert {(r[1], r[2]) for r in rows} == {("1", "20000")}
    records = [tmp_path / "records" / f"{p}.json" for p in ("head", "middle", "tail")]
    done = subprocess.run([sys.executable, "-m", "petriflow", "replay", str(PIPELINED),
                           *map(str, records)], cwd=REPO_ROOT, capture_output=True,
                          text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert "3 parts' records joined" in done.stdout


def test_a_crossing_place_that_is_no_buffer_or_notification_is_refused_naming_it():
    graph = _chain(1)
    net = compile_graph(graph, colours=True)
    # a net whose source-to-stage buffer were a node's own place: the cut would carry it
    buf = net.place_index["src.out->s0.x/buf[B]"]
    places = [dataclasses.replace(p, role="lock") if i == buf else p
              for i, p in enumerate(net.places)]
    odd = Net(net.name, places, net.transitions, net.pre, net.post, net.read, net.initial)
    with pytest.raises(DeployError, match=r"place 'src\.out->s0\.x/buf\[B\]' \(lock\) would "
                       r"be filled by part 'src' for part 's0'") as caught:
        partition(graph, {n: [n] for n in graph.nodes}, net=odd)
    assert caught.value.place == "src.out->s0.x/buf[B]"
