"""Every example is proved deadlock-free and runs in the simulated world to its mission's end."""

from __future__ import annotations

import functools
import importlib.util
import math
import sys
from pathlib import Path
from types import ModuleType

import pytest

from petriflow.check import (
    Verdict,
    check_deadlock,
    check_safe,
    prove_deadlock_free_by_state_equation,
    prove_safe,
)
from petriflow.compile import compile_graph
from petriflow.graph import load_graphs
from petriflow.robots import run_mission
from petriflow.runtime import Runtime, SimClock

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@functools.cache
def _module(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    if spec is None or spec.loader is None:
        raise AssertionError(f"cannot import example {name}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    sys.path.insert(0, str(EXAMPLES))  # the fetch examples import their neighbour
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(EXAMPLES))
    return module


@pytest.mark.parametrize("name", ["person_following", "patsy_mission"])
def test_example_file_defines_its_graph(name: str) -> None:
    (found, graph), = load_graphs(EXAMPLES / f"{name}.py")
    assert found == name and graph.level == "afg"


def test_person_following_is_deadlock_free() -> None:
    # The two delays interleave into tens of thousands of markings; the state equation
    # and the place invariants prove it without exploring (what petriflow check does).
    net = compile_graph(_module("person_following").graph, colours=True)
    deadlock, safe = prove_deadlock_free_by_state_equation(net), prove_safe(net)
    assert deadlock is not None and deadlock.verdict is Verdict.HOLDS
    assert safe is not None and safe.verdict is Verdict.HOLDS


def test_patsy_is_deadlock_free_and_safe() -> None:
    # What petriflow check proves.  The state space is astronomic: within a minute only the
    # structural proofs answer, so the portfolio must give them their time (with a 5 %
    # share of the searches' time, 1-safety took 270 s).
    net = compile_graph(_module("patsy_mission").graph, colours=True)
    deadlock = check_deadlock(net, timeout=60.0, structural=True)
    safe = check_safe(net, timeout=60.0, structural=True)
    assert deadlock.holds and deadlock.stats.method == "structural:state-equation"
    assert safe.holds and safe.stats.method == "structural:invariant"


@pytest.mark.slow
def test_the_stubborn_set_search_agrees_on_person_following() -> None:
    # the proofs above are sufficient conditions; the search, a second and independent
    # method, explores the 36,000 reduced markings of the two-delay graph
    net = compile_graph(_module("person_following").graph, colours=True)
    assert check_deadlock(net).verdict is Verdict.HOLDS


def test_the_robot_follows_the_person_to_the_corridors_end() -> None:
    example = _module("person_following")
    graph, link = example.build()
    with Runtime(graph, clock=SimClock()) as rt:
        assert run_mission(rt, link, duration=example.MISSION_TIME)
    assert not rt.incidents and not link.sim.collisions
    person = link.sim.world.people[0].pose(link.sim.time)
    robot = link.sim.robot("robot").pose
    assert robot.x >= 26.0 and math.hypot(person.x - robot.x, person.y - robot.y) < 4.0


def test_follow_slow_is_preempted_by_its_delay() -> None:
    # Turned away from the person, the robot finds no forward path: Follow Slow takes the
    # activity and its delay, not the path's end, hands it back to the tracker.
    example = _module("person_following")
    graph, _ = example.build(heading=2.0)
    with Runtime(graph, clock=SimClock()) as rt:
        rt.run(duration=example.SLOW_HOLD + 1.5)
    firings = rt.record.firings
    assert not rt.incidents

    def first(prefix: str, after: int = 0) -> int:
        return next(i for i, name in enumerate(firings) if i >= after
                    and name.startswith(prefix))

    handed = first("fast_plan.no_path->slow_plan.start/o")
    elapsed = first("slow_delay.elapsed/fire", handed)
    preempted = first("slow_follow.preempt/fire", elapsed)
    done = first("slow_follow.done/fire", handed)
    assert handed < elapsed < preempted < done  # done only after the preemption
    assert "active" in firings[done]  # the follower was still in charge
    assert first("slow_follow.done->track.resume/o", done) > done


def test_the_agv_delivers_the_container() -> None:
    example = _module("patsy_mission")
    graph, link = example.build()
    with Runtime(graph, clock=SimClock()) as rt:
        assert run_mission(rt, link, duration=example.MISSION_TIME)
    assert not rt.incidents and not link.sim.collisions
    steps = [message for _, message in link.log]
    assert steps[-1].startswith("container delivered")
    drop, agv = link.sim.world.location("drop_off"), link.sim.robot("agv").pose
    assert math.hypot(drop.x - agv.x, drop.y - agv.y) < 0.3
    assert link.lift < 0.01  # lowered again at the drop-off
    trajectory = link.sim.trajectory("agv")
    container = link.sim.world.location("container")
    under = ((trajectory[:, 1] - container.x) ** 2 + (trajectory[:, 2] - container.y) ** 2) < 0.1
    assert under.any()  # it went beneath the container


def test_an_example_writes_its_trajectory_plot(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run.png"
    assert _module("person_following").main(["--plot", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = capsys.readouterr().out
    assert "reached the corridor's end" in printed and "trajectory:" in printed
