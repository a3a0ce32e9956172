"""Missions under ``dora run``: the PATSY mission in two parts (the AGV with its simulation,
and its control), and a small mission whose end ends every part and the dataflow."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from petriflow.deploy import load_parts
from petriflow.runtime import load_record
from tests.conftest import REPO_ROOT
from tests.deploy.conftest import HERE, deploy, requires_dora

pytestmark = requires_dora

PATSY = REPO_ROOT / "examples" / "patsy_mission.py"
PATSY_MAP = REPO_ROOT / "examples" / "patsy_parts.toml"
PATSY_PARTS = PATSY_MAP.read_text()
TINY = HERE / "mission_graph.py"


def _replay(graph_file: Path, folder: Path, parts: tuple[str, ...]):
    records = [folder / "records" / f"{p}.json" for p in parts]
    assert all(r.exists() for r in records), sorted((folder / "records").iterdir())
    joined = folder / "joined.json"
    out = ["-o", str(joined)] if len(parts) > 1 else []
    done = subprocess.run([sys.executable, "-m", "petriflow", "replay", str(graph_file),
                           *map(str, records), *out],
                          cwd=REPO_ROOT, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    if len(parts) == 1:
        return load_record(records[0])
    assert f"{len(parts)} parts' records joined" in done.stdout
    return load_record(joined)


def _positions(log: str) -> list[tuple[float, float, float]]:
    return [(float(t), float(x), float(y)) for t, x, y in re.findall(
        r"\[t=\s*([\d.]+) s\] AGV at \(\s*([-\d.]+),\s*([-\d.]+)\)", log)]


def test_patsy_in_two_parts_drives_to_the_pickup_and_its_records_replay(tmp_path, dora_run):
    dataflow = deploy(PATSY, PATSY_PARTS, tmp_path, "--duration", "12")
    dora_run.start(dataflow)
    # 12 s of mission on the wall clock, after both parts have imported the mission
    status = dora_run.wait(timeout=60)
    log = dora_run.output()
    # the mission did not finish in 12 s: the AGV's part says so and exits 1, the control
    # part ends with it, cleanly
    assert status != 0
    assert re.search(r"petriflow part 'agv': ended \(mission unfinished: time is up\) after "
                     r"\d+ firings; tokens sent \d+, received \d+; 0 incidents", log), log[-3000:]
    assert re.search(r"petriflow part 'control': ended \(part 'agv' ended \(mission "
                     r"unfinished: time is up\)\)", log), log[-3000:]
    assert "error" not in "\n".join(line for line in log.splitlines()
                                    if "petriflow part" in line)
    # the AGV drove on the control part's commands: from the start (2, 2) towards the
    # pick-up, several metres in about 10 s of simulated time
    track = _positions(log)
    assert track[0][1:] == (2.0, 2.0) and track[-1][0] >= 5.0, track
    assert track[-1][1] > 3.5, track
    joined = _replay(PATSY, tmp_path, ("agv", "control"))
    fired = set(joined.firings)
    # the mission's stages so far: the planner got the activity from *init, its path went
    # to the follower with the activity, and the follower's commands reached the drive
    assert "*init->plan_pickup.start/o[E+]" in fired
    assert "plan_pickup.path->to_pickup.path/o[B+]" in fired
    assert "motion.out->drive.command/o[B]" in fired
    assert "to_pickup.done->approach.start/o[E+]" not in fired


def test_a_finished_mission_ends_both_parts_and_the_dataflow(tmp_path, dora_run):
    dataflow = deploy(TINY, 'robot = ["odom", "drive", "control"]\nbrain = ["ahead"]\n',
                      tmp_path)
    dora_run.start(dataflow)
    assert dora_run.wait(timeout=60) == 0, dora_run.output()[-3000:]
    log = dora_run.output()
    assert re.search(r"petriflow part 'robot': ended \(mission finished: out at x = 0\.4\d "
                     r"m\)", log), log[-3000:]
    assert re.search(r"petriflow part 'brain': ended \(part 'robot' ended \(mission "
                     r"finished: out at x = 0\.4\d m\)\)", log), log[-3000:]
    joined = _replay(TINY, tmp_path, ("robot", "brain"))
    assert "ahead.command->drive.command/o[B]" in set(joined.firings)


def test_patsy_in_one_part_on_a_simulated_clock_delivers_the_container(tmp_path, dora_run):
    # one part is one process, where a simulated clock holds: the whole mission in seconds
    nodes = [k for members in load_parts(PATSY_MAP).values() for k in members]
    assert len(nodes) == 19
    dataflow = deploy(PATSY, f"all = {json.dumps(nodes)}\n", tmp_path, "--sim-clock")
    dora_run.start(dataflow)
    assert dora_run.wait(timeout=60) == 0, dora_run.output()[-3000:]
    log = dora_run.output()
    assert re.search(r"petriflow part 'all': ended \(mission finished: container delivered, "
                     r"lift at 0\.0\d\d m\)", log), log[-3000:]
    assert _positions(log)[-1][0] >= 65.0
    _replay(PATSY, tmp_path, ("all",))


@pytest.mark.slow
def test_patsy_in_two_parts_delivers_the_container(tmp_path, dora_run):
    # the whole mission: 70 s of simulated time, paced in real time (about 75 s)
    dataflow = deploy(PATSY, PATSY_PARTS, tmp_path)
    dora_run.start(dataflow)
    assert dora_run.wait(timeout=200) == 0, dora_run.output()[-3000:]
    log = dora_run.output()
    assert re.search(r"petriflow part 'agv': ended \(mission finished: container "
                     r"delivered, lift at 0\.0\d\d m\)", log), log[-3000:]
    assert "petriflow part 'control': ended (part 'agv' ended (mission finished" in log
    joined = _replay(PATSY, tmp_path, ("agv", "control"))
    assert "lift_down.done->mission.complete/o[E]" in set(joined.firings) or \
        "lift_down.done->mission.complete/o[E+]" in set(joined.firings)
