"""Missions deployed in parts: the PATSY mission split into the AGV (with its simulation)
and its control, the rules for a simulation and a clock across parts, and a mission's end
reaching every part."""

from __future__ import annotations

import threading

import pytest

from petriflow.cli import main
from petriflow.compile import compile_graph
from petriflow.deploy import join_records, load_parts, partition
from petriflow.deploy._mission import bound_nodes, check_clock, simulation_part
from petriflow.deploy._part import run_part
from petriflow.errors import DeployError
from petriflow.graph import Graph, load_graph_file, node
from petriflow.robots.mission import find_mission
from petriflow.runtime import load_record, replay
from tests.conftest import REPO_ROOT
from tests.deploy.conftest import HERE
from tests.deploy.fake_dora import Bus

PATSY = REPO_ROOT / "examples" / "patsy_mission.py"
PATSY_PARTS = REPO_ROOT / "examples" / "patsy_parts.toml"
TINY = HERE / "mission_graph.py"


def _net_shape(net):
    return ([(p.name, p.role, p.element, p.colour) for p in net.places],
            [(t.name, t.role, t.element, net.pre[i], net.post[i], net.read[i])
             for i, t in enumerate(net.transitions)], net.initial)


@pytest.fixture(scope="module")
def patsy():
    loaded = load_graph_file(PATSY)
    mission = find_mission(loaded.namespace, str(PATSY))
    return loaded.graph(), mission.prepared_link


def test_the_split_patsy_net_is_the_unsplit_one(patsy):
    graph, link = patsy
    whole = compile_graph(graph, colours=True)
    split = partition(graph, load_parts(PATSY_PARTS))
    assert _net_shape(split.net) == _net_shape(whole)
    assert set(split.parts) == {"agv", "control"}
    assert set(split.transition_part) == {"agv", "control"}
    for p, owner in enumerate(split.place_part):
        takers = {split.transition_part[t] for t in (*whole.consumers[p], *whole.readers[p])}
        assert takers <= {owner}
    # between the parts go buffers forward and notifications back, nothing else
    crossing = {whole.places[whole.place_index[name]].role
                for k in split.links for name in k.places}
    assert crossing == {"buf", "nback"}
    assert {k.connection for k in split.links} >= {"laser.scan->payload.scan",
                                                   "motion.out->drive.command",
                                                   "lift_down.done->mission.complete"}
    # the init port starts the pick-up planner, and goes with it
    assert split.node_part["*init"] == "control"
    # the simulation lives in the AGV's part; no node of the control part touches it
    assert simulation_part(graph, split, link) == "agv"
    assert set(bound_nodes(graph, link)) == {"odom", "laser", "camera", "drive", "lift",
                                             "mission"}


def test_a_node_of_the_simulation_in_another_part_is_refused(patsy):
    graph, link = patsy
    parts = load_parts(PATSY_PARTS)
    parts = {"agv": [k for k in parts["agv"] if k != "lift"],
             "control": [*parts["control"], "lift"]}
    split = partition(graph, parts)  # a valid split of the net, but not of the simulation
    with pytest.raises(DeployError, match=r"node 'lift' of part 'control' talks to the "
                       r"mission's simulation, as 'odom', .* of part 'agv' do") as caught:
        simulation_part(graph, split, link)
    assert (caught.value.node, caught.value.part) == ("lift", "control")


def test_deploy_refuses_the_split_simulation_and_the_sim_clock(tmp_path, capsys):
    text = PATSY_PARTS.read_text().replace('"lift", "mission"', '"mission"')
    text = text.replace('"lifting"]', '"lifting", "lift"]')
    (tmp_path / "parts.toml").write_text(text)
    out = tmp_path / "df.yml"
    assert main(["deploy", str(PATSY), "--parts", str(tmp_path / "parts.toml"),
                 "-o", str(out)]) == 2
    assert "node 'lift' of part 'control' talks to the mission's simulation" in \
        capsys.readouterr().err
    assert main(["deploy", str(PATSY), "--parts", str(PATSY_PARTS), "-o", str(out),
                 "--sim-clock"]) == 2
    err = capsys.readouterr().err
    assert "--sim-clock: a simulated clock cannot hold across the 2 parts agv, control" in err
    assert "runs on the wall clock" in err
    assert not out.exists()
    assert main(["deploy", str(PATSY), "--parts", str(PATSY_PARTS), "-o", str(out)]) == 0
    assert "the mission's simulation is in part 'agv'" in capsys.readouterr().out
    assert "--sim-clock" not in out.read_text()


def test_the_sim_clock_holds_in_one_part():
    graph = load_graph_file(HERE / "chain_graph.py").graph()
    check_clock(partition(graph, {"all": list(graph.nodes)}), True)
    with pytest.raises(DeployError) as caught:
        check_clock(partition(graph, {"a": ["source"], "b": ["double", "as_array", "sink"]}),
                    True)
    assert caught.value.option == "--sim-clock"


def test_an_init_port_goes_with_the_nodes_it_starts():
    @node
    def go(start: object) -> None: ...

    g = Graph("two_starts", level="afg")
    init = g.add_init()
    a, b = g.add(go, "a"), g.add(go, "b")
    g.connect(init, a.start, active=True)
    g.connect(init, b.start, active=True)
    assert partition(g, {"p": ["a", "b"]}).node_part["*init"] == "p"
    with pytest.raises(DeployError, match=r"init port 'init' of graph 'two_starts' starts "
                       r"nodes of parts 'p', 'q' \(a, b\)"):
        partition(g, {"p": ["a"], "q": ["b"]})


def test_the_end_of_a_mission_ends_every_part_and_the_records_replay(tmp_path):
    loaded = load_graph_file(TINY)
    mission = find_mission(loaded.namespace, str(TINY))
    graph, link = loaded.graph(), mission.prepared_link
    split = partition(graph, {"robot": ["odom", "drive", "control"], "brain": ["ahead"]})
    assert simulation_part(graph, split, link) == "robot"
    bus = Bus(split)
    outcomes = {}

    def run(part, **options):
        outcomes[part] = run_part(graph, split, part, node=bus.node(part),
                                  record=tmp_path / f"{part}.json", **options)

    brain = threading.Thread(target=run, args=("brain",))
    brain.start()
    run("robot", mission=link, duration=mission.time)
    brain.join(timeout=30)
    assert not brain.is_alive()
    robot = outcomes["robot"]
    assert robot.finished is True and robot.reason.startswith("mission finished: out at x = ")
    assert outcomes["brain"].finished is None
    assert outcomes["brain"].reason == f"part 'robot' ended ({robot.reason})"
    # the robot drove on the brain's commands, paced by the wall clock: about a second
    assert link.sim.robot("r").pose.x >= 0.4 and 0.5 < link.sim.time < 5.0
    assert robot.sent > 10 and outcomes["brain"].received == robot.sent
    net = compile_graph(graph, colours=True)
    joined = join_records(net, {p: load_record(tmp_path / f"{p}.json") for p in split.parts})
    replay(net, joined)
    assert len(joined.firings) == robot.firings + outcomes["brain"].firings
