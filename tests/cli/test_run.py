"""``petriflow run`` on mission files (``petriflow/cli/_run.py``): run to the mission's end,
draw the trajectory; how a run ends (its duration under a slow or a stuck handler, a real
Ctrl-C: exit 130 with a record that replays); the plain runs are tested in
``tests/runtime/test_run_command.py``."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from petriflow.cli import main, run_mission_main
from petriflow.compile import compile_graph
from petriflow.errors import GraphFileError
from petriflow.graph import load_graphs
from petriflow.robots import Mission, find_mission
from petriflow.runtime import load_record, replay

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
PNG = b"\x89PNG\r\n\x1a\n"

#: A robot that stands still; the mission is over after ``{finish}`` simulated seconds.
MISSION_FILE = '''
from petriflow.graph import Graph, Input, Node
from petriflow.messages import RobotState
from petriflow.robots import OdometrySource, SimLink, bind
from petriflow.sim import OmniRobot, Simulation, World

MISSION_TIME = {time}


class Finish(Node):
    state = Input(RobotState)
    link = None

    def process(self, state):
        if state.time >= {finish}:
            type(self).link.finish("over at t=%.1f" % state.time)


def build(echo=None):
    sim = Simulation(World())
    sim.add_robot("r", OmniRobot())
    link = SimLink(sim, dt=0.1, echo=echo)
    g = Graph("tiny")
    odom = g.add(bind(OdometrySource, link, "r", rate=10.0), "odom")
    finish = g.add(type("Finish", (Finish,), {{"link": link, "__module__": __name__}}),
                   "finish")
    g.connect(odom.state, finish.state)
    return g, link


graph, link = build()
idle = Graph("idle")
graphs = [graph, idle]
'''

PLAIN_FILE = '''
from petriflow import Graph, node

@node
def count() -> int:
    return 1

graph = Graph("plain")
graph.add(count, "count")
'''


def write(tmp_path: Path, text: str, name: str = "tiny_mission.py") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_a_mission_runs_to_its_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, MISSION_FILE.format(time=5.0, finish=1.0))
    assert main(["run", path, "--sim-clock"]) == 0
    out = capsys.readouterr().out
    assert "over at t=1." in out and "(the mission finished)" in out
    # the run stops soon after finish() (11 firings a tick), not at MISSION_TIME
    firings = int(out.split("graph 'tiny': ")[1].split()[0])
    assert 0 < firings < 11 * 20


def test_a_mission_out_of_time_exits_1(tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, MISSION_FILE.format(time=1.0, finish=3.0))
    assert main(["run", path, "--sim-clock"]) == 1
    assert "(mission unfinished: time is up)" in capsys.readouterr().out
    # --duration overrides MISSION_TIME
    assert main(["run", path, "--sim-clock", "--duration", "4"]) == 0
    assert "over at t=3." in capsys.readouterr().out


def test_plot_writes_the_trajectory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, MISSION_FILE.format(time=5.0, finish=0.5))
    out = tmp_path / "run.png"
    assert main(["run", path, "--sim-clock", "--plot", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG
    assert f"trajectory: {out}" in capsys.readouterr().out


def test_plot_without_a_simulated_world_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run.png"
    plain = write(tmp_path, PLAIN_FILE, "plain.py")
    assert main(["run", plain, "--sim-clock", "--steps", "5", "--plot", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--plot" in err and "no simulated world" in err and err.count("\n") == 1
    # another graph of a mission file is no mission either
    mission = write(tmp_path, MISSION_FILE.format(time=5.0, finish=1.0))
    assert main(["run", mission, "--graph", "idle", "--plot", str(out)]) == 2
    assert "graph 'idle'" in capsys.readouterr().err
    assert not out.exists()


def test_another_graph_of_a_mission_file_runs_plainly(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mission = write(tmp_path, MISSION_FILE.format(time=5.0, finish=1.0))
    assert main(["run", mission, "--graph", "idle", "--sim-clock"]) == 0
    assert "graph 'idle': 0 firings" in capsys.readouterr().out
    assert main(["run", mission, "--graph", "tiny", "--sim-clock"]) == 0
    assert "(the mission finished)" in capsys.readouterr().out


@pytest.mark.parametrize("time, build, message", [
    ("-1", "build", "MISSION_TIME is -1; give the seconds"),
    ("'soon'", "build", "MISSION_TIME is 'soon'"),
    ("5", "None", "defines MISSION_TIME but no function build(echo)"),
    ("5", "lambda echo=None: graph", "build(echo) returned Graph("),
])
def test_a_broken_mission_protocol_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                           time: str, build: str, message: str) -> None:
    text = MISSION_FILE.format(time=5.0, finish=1.0) + f"MISSION_TIME = {time}\n" \
        f"build = {build}\n"
    assert main(["run", write(tmp_path, text), "--sim-clock"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_find_mission_reads_the_protocol() -> None:
    assert find_mission({"build": print}, "f.py") is None  # no MISSION_TIME: no mission
    nothing = lambda echo=None: None  # noqa: E731
    mission = find_mission({"MISSION_TIME": 2, "build": nothing}, "f.py")
    assert mission == Mission(nothing, 2.0, "f.py")
    returned = re.escape("'f.py': build(echo) returned None; a mission")
    with pytest.raises(GraphFileError, match=returned):
        mission.start()
    failed = re.escape("build(echo) failed: TypeError: 'echo' is an")
    with pytest.raises(GraphFileError, match=failed):
        Mission(print, 2.0, "f.py").start()


def test_the_script_runner_is_the_same_run(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    from petriflow.graph import load_graph_file

    loaded = load_graph_file(write(tmp_path, MISSION_FILE.format(time=5.0, finish=1.0)))
    mission = find_mission(loaded.namespace, "tiny_mission.py")
    assert mission is not None
    out = tmp_path / "run.png"
    assert run_mission_main(mission, "A tiny mission.", ["--plot", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "over at t=1." in printed and "(the mission finished)" in printed
    assert out.read_bytes()[:8] == PNG
    assert run_mission_main(mission, "", ["--steps", "-1"]) == 2
    assert "argument --steps: '-1' is not a count" in capsys.readouterr().err


def test_the_person_following_mission_runs_to_the_corridors_end(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run.png"
    code = main(["run", str(EXAMPLES / "person_following.py"), "--sim-clock", "--plot",
                 str(out)])
    printed = capsys.readouterr().out
    assert code == 0 and "reached the corridor's end" in printed
    assert out.read_bytes()[:8] == PNG


def test_a_failing_build_shows_the_files_traceback_only(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    # found by the fuzz campaign: the frame of the command that calls build() was shown
    path = tmp_path / "exits_in_build.py"
    path.write_text("from petriflow import Graph\n\ngraph = Graph('g')\nMISSION_TIME = 1\n\n"
                    "def build(echo):\n    raise SystemExit(2)\n")
    assert main(["run", str(path), "--sim-clock"]) == 2
    assert capsys.readouterr().err.splitlines() == [
        f"petriflow run: error: {str(path)!r}: build(echo) failed (line 7): SystemExit: the "
        f"file exits (sys.exit(2)); a graph file defines graphs, it must not exit",
        "Traceback (most recent call last):",
        f'  File "{path}", line 7, in build',
        "    raise SystemExit(2)",
        "SystemExit: 2"]


#: A source whose runs take ``{seconds}`` s each and that leaves the file ``{started}`` when
#: it first runs, into a node that takes ``{stuck}`` s.
SLOW_FILE = '''
import pathlib, time
from petriflow import Graph, node
from tests.common_nodes import sink

@node
def slow() -> int:
    pathlib.Path({started!r}).touch()
    time.sleep({seconds})
    return 1

@node
def stuck(x: int) -> int:
    time.sleep({stuck})
    return x


graph = Graph("slow")
graph.connect(graph.add(slow, "src").out, graph.add(stuck, "stuck").x)
graph.connect(graph.handle("stuck").out, graph.add(sink, "sink").x)
'''


def _petriflow(*args: str) -> subprocess.Popen[str]:
    """``python -m petriflow ARGS`` of this checkout, in a process of its own."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.Popen([sys.executable, "-m", "petriflow", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_a_run_ends_at_its_duration_after_a_slow_handler(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, SLOW_FILE.format(started=str(tmp_path / "started"), seconds=1.5,
                                            stuck=0.0), "slow.py")
    assert main(["run", path, "--duration", "0.3", "--no-progress"]) == 0
    out = capsys.readouterr().out
    wall = float(out.split(" firings in ")[1].split()[0])
    assert "(time is up)" in out and wall < 3.0  # one 1.5 s handler, not 64 firings' worth


@pytest.mark.parametrize("scheduler", ["sequential", "threaded"])
def test_ctrl_c_exits_130_with_a_record_that_replays(tmp_path: Path, scheduler: str) -> None:
    started, record = tmp_path / "started", tmp_path / "run.json"
    path = write(tmp_path, SLOW_FILE.format(started=str(started), seconds=0.005, stuck=0.0),
                 "slow.py")
    run = _petriflow("run", path, "--scheduler", scheduler, "--record", str(record),
                     "--no-progress")
    try:
        deadline = time.monotonic() + 60
        while not started.exists() and time.monotonic() < deadline and run.poll() is None:
            time.sleep(0.05)
        time.sleep(0.3)  # a run of several messages
        run.send_signal(signal.SIGINT)
        out, err = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
            run.communicate()
    assert run.returncode == 130, err
    assert "petriflow run: interrupted" in err and "graph 'slow': " in out
    graph = dict(load_graphs(path))["slow"]
    loaded = load_record(record)
    assert len(loaded.firings) > 0
    assert len(replay(compile_graph(graph, colours=True), loaded)) > 0


def test_the_threaded_scheduler_ends_at_its_duration_and_names_a_stuck_node(
        tmp_path: Path) -> None:
    path = write(tmp_path, SLOW_FILE.format(started=str(tmp_path / "started"), seconds=0.0,
                                            stuck=120.0), "slow.py")
    run = _petriflow("run", path, "--scheduler", "threaded", "--duration", "0.5",
                     "--no-progress")
    try:
        out, err = run.communicate(timeout=60)  # it does not wait the 120 s of the handler
    finally:
        if run.poll() is None:
            run.kill()
            run.communicate()
    assert run.returncode == 0, err
    assert "(time is up)" in out
    assert "petriflow run: node 'stuck' was still running when the run ended" in err


#: The same robot, declared as a ``Mission`` that counts its builds.
DECLARED_FILE = MISSION_FILE.replace("MISSION_TIME = {time}\n", "").replace(
    "graph, link = build()\n", "BUILDS = []\n\n\ndef counted(echo=None):\n"
    "    BUILDS.append(echo)\n    print('built', len(BUILDS))\n    return build(echo)\n\n\n"
    "MISSION = Mission(counted, time={time})\ngraph, link = MISSION.prepare()\n").replace(
    "from petriflow.robots import OdometrySource, SimLink, bind\n",
    "from petriflow.robots import Mission, OdometrySource, SimLink, bind\n")


def test_a_declared_mission_is_built_once_per_command(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    from petriflow.graph import load_graph_file

    path = write(tmp_path, DECLARED_FILE.format(time=5.0, finish=1.0))
    loaded = load_graph_file(path)
    assert len(loaded.namespace["BUILDS"]) == 1  # the module-level prepare()
    mission = find_mission(loaded.namespace, path)
    assert mission is loaded.namespace["MISSION"] and mission.file == path
    graph, link = mission.start()
    assert (graph, link) == (loaded.namespace["graph"], loaded.namespace["link"])
    assert len(loaded.namespace["BUILDS"]) == 1
    assert mission.start()[0] is not graph  # a second run needs a fresh world
    assert len(loaded.namespace["BUILDS"]) == 2
    # the command: one build (the file's own), then the run to the mission's end
    capsys.readouterr()
    assert main(["run", path, "--sim-clock"]) == 0
    out = capsys.readouterr().out
    assert "built 1" in out and "built 2" not in out and "over at t=1." in out


def test_another_graph_of_a_mission_file_runs_without_the_mission(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, DECLARED_FILE.format(time=5.0, finish=1.0))
    assert main(["run", path, "--graph", "idle", "--steps", "5"]) == 0
    out = capsys.readouterr().out
    assert "built 1" in out and "built 2" not in out and "over at" not in out


def test_a_mission_that_is_not_one_is_refused(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bad.py"
    path.write_text("from petriflow import Graph\n\ngraph = Graph('g')\nMISSION = 3\n")
    assert main(["run", str(path)]) == 2
    assert "MISSION is 3; declare MISSION = Mission(build, time=SECONDS)" in \
        capsys.readouterr().err
    with pytest.raises(GraphFileError, match=r"the mission's time is -1"):
        Mission(print, -1)


def test_checking_a_mission_file_imports_and_builds_it_once(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # the fsm-equivalence check reads the FSMs from the file check imported already
    path = write(tmp_path, DECLARED_FILE.format(time=5.0, finish=1.0))
    assert main(["check", path, "--property", "deadlock,fsm-equivalence"]) == 2
    captured = capsys.readouterr()
    assert "names no FSM" in captured.err  # the mission graph has none
    assert captured.out.count("built ") == 1, captured.out
