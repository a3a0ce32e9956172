"""What the deployment tests share: whether dora-rs is installed, and a runner for
``dora run`` that never leaves a process behind."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import REPO_ROOT

#: Why the tests that run a dataflow skip, and how to get dora-rs.
NO_DORA = ("dora-rs is not installed (pip install -e '.[dora]', which brings the dora CLI "
           "with its coordinator and daemon; .ci/run installs it)")
HERE = Path(__file__).resolve().parent


def has_dora() -> bool:
    """Whether the dora CLI and its Python node API are here."""
    try:
        import dora  # noqa: F401
    except ImportError:
        return False
    return shutil.which("dora") is not None


requires_dora = pytest.mark.skipif(not has_dora(), reason=NO_DORA)


class DoraRun:
    """``dora run`` of one dataflow in a process group of its own; :meth:`stop` kills
    the group (daemon and nodes), and the fixture calls it in teardown."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.proc: subprocess.Popen[str] | None = None
        self.log = folder / "dora.log"

    def env(self) -> dict[str, str]:
        """The environment every part gets: this checkout first on the path."""
        return {"PYTHONPATH": str(REPO_ROOT)}

    def start(self, dataflow: Path) -> subprocess.Popen[str]:
        with self.log.open("w") as log:
            self.proc = subprocess.Popen(
                ["dora", "run", str(dataflow)], cwd=self.folder, text=True,
                stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        return self.proc

    def wait(self, timeout: float) -> int:
        if self.proc is None:
            raise AssertionError("no dataflow was started")
        return self.proc.wait(timeout=timeout)

    def output(self) -> str:
        return self.log.read_text(errors="replace")

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout=10)
        if self.proc is not None:
            # nodes of a killed daemon are in the same session: end those left over
            subprocess.run(["pkill", "-9", "-s", str(self.proc.pid)], check=False)


@pytest.fixture
def dora_run(tmp_path: Path) -> Iterator[DoraRun]:
    """A :class:`DoraRun` in ``tmp_path``, stopped (with every node) at teardown."""
    run = DoraRun(tmp_path)
    try:
        yield run
    finally:
        run.stop()


def deploy(graph_file: Path, parts: str, folder: Path, *extra: str) -> Path:
    """``petriflow deploy`` of ``graph_file`` with the parts map text ``parts``."""
    (folder / "parts.toml").write_text(parts, encoding="utf-8")
    out = folder / "dataflow.yml"
    done = subprocess.run(
        [sys.executable, "-m", "petriflow", "deploy", str(graph_file), "--parts",
         str(folder / "parts.toml"), "-o", str(out), "--env", f"PYTHONPATH={REPO_ROOT}",
         *extra], cwd=REPO_ROOT, capture_output=True, text=True, check=False)
    if done.returncode:
        raise AssertionError(done.stderr)
    return out
