"""Tests of the ``petriflow`` command as a whole and of its input loader (petriflow/cli)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from petriflow import __version__
from petriflow.cli import _COMMANDS, main
from petriflow.cli._load import _LOADERS, load_nets
from petriflow.errors import PetriflowError
from petriflow.nets import Net
from petriflow.nets.pnml import write_pnml
from tests.conftest import REPO_ROOT


def petriflow(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "petriflow", *args], capture_output=True,
                          text=True, cwd=REPO_ROOT, timeout=60, check=False)


@pytest.fixture
def pnml(tmp_path: Path) -> Path:
    path = tmp_path / "toggle.pnml"
    write_pnml(Net.from_arcs(pre={"on": ["off"]}, post={"on": ["lit"]}, initial={"off": 1},
                             name="toggle"), path)
    return path


# -- the command ------------------------------------------------------------------------------


def test_info_and_render_are_commands() -> None:
    assert {"info", "render"} <= set(_COMMANDS)


def test_no_command_prints_help_and_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    err = capsys.readouterr().err
    assert "usage: petriflow" in err and "info" in err and "render" in err


def test_unknown_command_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["frobnicate"])
    assert info.value.code == 2


def test_a_subprocess_run(pnml: Path, tmp_path: Path) -> None:
    version = petriflow("--version")
    assert (version.returncode, version.stdout.strip()) == (0, f"petriflow {__version__}")

    info = petriflow("info", str(pnml))
    assert info.returncode == 0 and info.stderr == ""
    assert info.stdout.startswith("net 'toggle'\n  places       2\n")

    out = tmp_path / "toggle.dot"
    drawn = petriflow("render", str(pnml), "-o", str(out))
    assert drawn.returncode == 0 and out.read_text(encoding="utf-8").startswith("digraph toggle")

    bad = petriflow("info", str(tmp_path / "toggle.txt"))
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.splitlines() == [
        f"petriflow info: error: cannot read {str(tmp_path / 'toggle.txt')!r}: unknown suffix "
        f"'.txt'; petriflow reads .pnml, .py files"
    ]
    assert "Traceback" not in bad.stderr


# -- the loader -------------------------------------------------------------------------------


def test_load_nets_reads_pnml(pnml: Path) -> None:
    [(name, net)] = load_nets(pnml)
    assert name == "toggle" and net.describe_marking(net.initial) == {"off": 1}
    assert load_nets(str(pnml)) == [(name, net)]


def test_load_nets_takes_the_suffix_in_any_case(pnml: Path) -> None:
    upper = pnml.with_suffix(".PNML")
    pnml.rename(upper)
    assert [name for name, _ in load_nets(upper)] == ["toggle"]


@pytest.mark.parametrize(("name", "message"), [
    ("model.txt",
     "cannot read 'model.txt': unknown suffix '.txt'; petriflow reads .pnml, .py files"),
    ("model", "cannot read 'model': unknown suffix (none); petriflow reads .pnml, .py files"),
])
def test_load_nets_refuses_unknown_suffixes(name: str, message: str) -> None:
    with pytest.raises(PetriflowError) as info:
        load_nets(name)
    assert str(info.value) == message


def test_load_nets_refuses_missing_files(tmp_path: Path) -> None:
    with pytest.raises(PetriflowError, match="no such file"):
        load_nets(tmp_path / "absent.pnml")
    (tmp_path / "folder.pnml").mkdir()
    with pytest.raises(PetriflowError, match="no such file"):
        load_nets(tmp_path / "folder.pnml")


def test_a_new_format_plugs_in_at_one_place(tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    net = Net.from_arcs(pre={"t": ["p"]})
    monkeypatch.setitem(_LOADERS, ".py", lambda path: [("g", net), ("h", net)])
    (tmp_path / "graph.py").write_text("")
    assert load_nets(tmp_path / "graph.py") == [("g", net), ("h", net)]
    with pytest.raises(PetriflowError, match=r"petriflow reads \.pnml, \.py files"):
        load_nets("x.txt")


OPEN_INPUT = '''
from petriflow import Graph, node

@node
def frames() -> int: ...

@node
def pair(x: int, y: int) -> None: ...

graph = Graph("open")
graph.connect(graph.add(frames, "cam").out, graph.add(pair, "join").x)
'''


@pytest.mark.parametrize("command", [["check"], ["render", "-o", "{out}"], ["run", "--steps",
                                     "10"], ["info"]], ids=["check", "render", "run", "info"])
def test_every_command_refuses_a_graph_with_an_unconnected_input(
        command: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "open.py"
    path.write_text(OPEN_INPUT)
    out = tmp_path / "open.dot"
    argv = [command[0], str(path), *(a.format(out=out) for a in command[1:])]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "input join.y is not optional and has no connection" in err
    assert "[rule: unconnected-input]" in err and not out.exists()
