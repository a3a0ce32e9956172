"""The fetch-and-delivery robot twice (SDF+ with its FSM, and AFG): both are deadlock-free,
both deliver the cube in the simulated arena, and their control sub-graphs are proved
trace-equivalent, through the API and the command line; a wrong mapping or a wrongly
wired AFG is refuted with the run that tells them apart."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import pytest

from petriflow.check import Verdict, check_deadlock
from petriflow.cli import main
from petriflow.compile import compile_graph
from petriflow.equiv import check_equivalent, load_mapping
from petriflow.graph import GraphFile, load_graph_file
from petriflow.robots import run_mission
from petriflow.runtime import Runtime, SimClock

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SDF, AFG = EXAMPLES / "fetch_delivery_sdf.py", EXAMPLES / "fetch_delivery_afg.py"
MAP = EXAMPLES / "fetch_delivery.toml"


@functools.cache
def _file(path: Path) -> GraphFile:
    return load_graph_file(path)


def _mapping() -> dict[str, tuple[list[str], list[str]]]:
    mapping, equivalence = load_mapping(MAP)
    assert equivalence == "trace"
    return mapping


@pytest.mark.parametrize(("path", "level", "names"), [
    (SDF, "sdf+", ["fetch_sdf", "fetch_sdf_control"]),
    (AFG, "afg", ["fetch_afg", "fetch_afg_control"]),
])
def test_each_file_defines_the_mission_and_its_control(path: Path, level: str,
                                                       names: list[str]) -> None:
    file = _file(path)
    assert [n for n, _ in file.graphs] == names
    assert all(g.level == level for _, g in file.graphs)
    assert bool(file.graph(names[0]).fsms) == (level == "sdf+")


@pytest.mark.parametrize(("path", "name"), [
    (SDF, "fetch_sdf"), (SDF, "fetch_sdf_control"),
    (AFG, "fetch_afg"), (AFG, "fetch_afg_control"),
])
def test_the_graphs_are_deadlock_free(path: Path, name: str) -> None:
    net = compile_graph(_file(path).graph(name), colours=True)
    assert check_deadlock(net, progress=False).verdict is Verdict.HOLDS


@pytest.mark.parametrize("path", [SDF, AFG])
def test_the_robot_delivers_the_cube_at_its_station(path: Path) -> None:
    ns = _file(path).namespace
    graph, link = ns["build"]()
    with Runtime(graph, clock=SimClock()) as rt:
        assert run_mission(rt, link, duration=ns["MISSION_TIME"])
    ops = link.sim.operators("robot")  # the world's, reached by the robot through ports
    assert not rt.incidents and not link.sim.collisions
    (delivery,) = ops.delivered
    station = link.sim.world.location(f"delivery_{delivery.label}")
    assert delivery.label == 1 and ops.hopper is None and ops.known == {1, 2, 3, 4}
    assert math.hypot(delivery.pose.x - station.x, delivery.pose.y - station.y) < 0.4
    assert delivery.time < ns["MISSION_TIME"]
    assert link.log[-1][1].startswith("cube 1 delivered")
    # it fetched the cube at the filling station first
    filling = link.sim.world.location("filling_1")
    trajectory = link.sim.trajectory("robot")
    near = (trajectory[:, 1] - filling.x) ** 2 + (trajectory[:, 2] - filling.y) ** 2 < 0.5 ** 2
    assert near.any()


def test_the_control_sub_graphs_are_trace_equivalent_not_branching_bisimilar() -> None:
    sdf, afg = _file(SDF).graph("fetch_sdf_control"), _file(AFG).graph("fetch_afg_control")
    assert check_equivalent(sdf, afg, _mapping(), equivalence="trace").holds
    # the SDF+ behaviour commits to an exit before its FSM takes the transition
    branching = check_equivalent(sdf, afg, _mapping(), equivalence="branching")
    assert branching.violated and branching.details["side"] == "b"
    assert branching.details["trace"][-1] in ("station N is known", "station N is unknown")


def test_the_cli_proves_the_equivalence(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["equiv", f"{SDF}:fetch_sdf_control", f"{AFG}:fetch_afg_control",
                 "--map", str(MAP)])
    out = capsys.readouterr().out
    assert code == 0, out
    assert out.startswith("fetch_sdf_control ~ fetch_afg_control: trace equivalence holds")


def test_a_mapping_that_swaps_two_exits_is_refuted(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    text = MAP.read_text()
    known, unknown = "fetch.known->deliver", "fetch.unknown->find"
    swapped = tmp_path / "swapped.toml"
    swapped.write_text(text.replace(known, "@").replace(unknown, known).replace("@", unknown))
    code = main(["equiv", f"{SDF}:fetch_sdf_control", f"{AFG}:fetch_afg_control",
                 "--map", str(swapped)])
    out = capsys.readouterr().out
    assert code == 1
    assert "violated after go·timeout·station N is" in out
    assert "model A:" in out and "model B:" in out


def test_an_afg_wired_to_the_wrong_state_is_refuted() -> None:
    ns = _file(AFG).namespace
    wrong = [(e, "fetch" if e == "find.found" else t) for e, t in ns["HANDOVERS"]]
    graph, nodes = ns["_fetch_delivery"].control_graph("wrong_afg", "afg", ns["BEHAVIOURS"])
    ns["_control"](graph, nodes, wrong)
    mapping = dict(_mapping())
    mapping["station N found"] = (mapping["station N found"][0],
                                  ["activity:find.found->fetch.start"])
    result = check_equivalent(_file(SDF).graph("fetch_sdf_control"), graph, mapping,
                              equivalence="trace")
    assert result.violated
    # after the search, the SDF+ robot delivers; the miswired AFG fetches again
    assert result.details["trace"][:4] == ("go", "timeout", "station N is unknown",
                                           "station N found")
    assert result.details["side"] == "a" and result.details["label"] == "cube delivered"
    assert result.details["b_transitions"][-1].startswith("find.found/fire")
