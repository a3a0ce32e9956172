"""Deployed graphs under ``dora run``: two and three parts on this machine, a part killed."""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from tests.conftest import REPO_ROOT
from tests.deploy.conftest import HERE, deploy, requires_dora

pytestmark = requires_dora

CHAIN = HERE / "chain_graph.py"


def _replay(records: list[Path]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "petriflow", "replay", str(CHAIN),
                           *map(str, records)], cwd=REPO_ROOT, capture_output=True,
                          text=True, check=False)


def test_two_parts_run_the_chain_and_their_records_replay(tmp_path, dora_run):
    out = tmp_path / "sink.txt"
    dataflow = deploy(CHAIN, 'front = ["source", "double"]\nback = ["as_array", "sink"]\n',
                      tmp_path, "--steps", "3000", "--env", f"PETRIFLOW_TEST_OUT={out}")
    dora_run.start(dataflow)
    assert dora_run.wait(timeout=120) == 0, dora_run.output()[-3000:]
    rows = [line.split() for line in out.read_text().splitlines()]
    values = [float(r[0]) for r in rows]
    # every message the sink got is double(n) for n = 0, 1, 2 ... in order: none lost; the
    # arrays (160 kB, over dora's raw path) arrived whole
    assert len(values) > 20
    assert values == [2.0 * n for n in range(len(values))]
    assert {(r[1], r[2]) for r in rows} == {("1", "20000")}
    records = [tmp_path / "records" / "front.json", tmp_path / "records" / "back.json"]
    done = _replay(records)
    assert done.returncode == 0, done.stderr
    assert "2 parts' records joined" in done.stdout


def _pids(log: str) -> dict[str, int]:
    return {m[1]: int(m[2]) for m in re.finditer(r"(\w+): spawner spawned node with pid (\d+)",
                                                log)}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie has ended: its parent (the daemon) just has not reaped it yet
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def test_killing_one_of_three_parts_stops_the_others_naming_it(tmp_path, dora_run):
    out = tmp_path / "sink.txt"
    dataflow = deploy(CHAIN, 'head = ["source"]\nmiddle = ["double", "as_array"]\n'
                      'tail = ["sink"]\n', tmp_path, "--duration", "60",
                      "--env", f"PETRIFLOW_TEST_OUT={out}")
    dora_run.start(dataflow)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (out.exists() and len(out.read_text()) > 50):
        time.sleep(0.1)
    pids = _pids(dora_run.output())
    assert set(pids) == {"head", "middle", "tail"}, dora_run.output()[-2000:]
    os.kill(pids["middle"], signal.SIGKILL)
    killed = time.monotonic()
    while time.monotonic() - killed < 5 and (_alive(pids["head"]) or _alive(pids["tail"])):
        time.sleep(0.02)
    stopped = time.monotonic() - killed
    assert stopped < 2.0, f"the others still ran {stopped:.2f} s after the kill"
    dora_run.wait(timeout=30)
    log = dora_run.output()
    for part, connection in (("head", "source.out->double.x"),
                             ("tail", "as_array.out->sink.x")):
        assert re.search(rf"petriflow part '{part}': error: part 'middle' died .*"
                         rf"{re.escape(connection)}", log), log[-3000:]
    # the survivors wrote their records as they stopped (the dead part's share died with it)
    records = [tmp_path / "records" / f"{p}.json" for p in ("head", "tail")]
    assert all(r.exists() for r in records)


def test_a_part_that_stops_answering_is_named_after_the_timeout(tmp_path, dora_run):
    out = tmp_path / "sink.txt"
    dataflow = deploy(CHAIN, 'head = ["source"]\nmiddle = ["double", "as_array"]\n'
                      'tail = ["sink"]\n', tmp_path, "--duration", "60",
                      "--answer-timeout", "5", "--env", f"PETRIFLOW_TEST_OUT={out}")
    dora_run.start(dataflow)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (out.exists() and len(out.read_text()) > 50):
        time.sleep(0.1)
    pids = _pids(dora_run.output())
    os.kill(pids["middle"], signal.SIGSTOP)  # alive, but silent (teardown kills it)
    stopped = time.monotonic()
    while time.monotonic() - stopped < 20 and (_alive(pids["head"]) or _alive(pids["tail"])):
        time.sleep(0.02)
    took = time.monotonic() - stopped
    assert 5.0 <= took < 10.0, f"the others stopped {took:.2f} s after the part went silent"
    with contextlib.suppress(ProcessLookupError):  # dora may have ended it already
        os.kill(pids["middle"], signal.SIGKILL)
    dora_run.wait(timeout=30)
    log = dora_run.output()
    for part in ("head", "tail"):
        assert re.search(rf"petriflow part '{part}': error: part 'middle' has not answered "
                         rf"for 5 s", log), log[-3000:]
