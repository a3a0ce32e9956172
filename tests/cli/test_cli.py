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
    assert main(["frobnicate"]) == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'frobnicate'" in err and err.count("\n") == 1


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


# -- how a command ends: nothing escapes main ---------------------------------------------------


def test_a_graph_files_error_is_one_line_then_its_own_traceback(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "broken.py"
    path.write_text("import petriflow\n\n@petriflow.graph_factory\ndef g():\n"
                    "    return helper()\n\ndef helper():\n    raise RuntimeError('boom')\n")
    assert main(["check", str(path)]) == 2
    first, *rest = capsys.readouterr().err.splitlines()
    assert first == (f"petriflow check: error: {str(path)!r}: graph factory g() failed "
                     f"(line 8): RuntimeError: boom")
    assert rest == ["Traceback (most recent call last):",
                    f'  File "{path}", line 5, in g',
                    "    return helper()",
                    "           ^^^^^^^^",
                    f'  File "{path}", line 8, in helper',
                    "    raise RuntimeError('boom')",
                    "RuntimeError: boom"]


@pytest.mark.parametrize("body", ["import sys\nsys.exit()\n", "raise SystemExit(0)\n",
                                  "raise KeyboardInterrupt\n", "raise BaseException('x')\n"])
@pytest.mark.parametrize("command", [["check"], ["info"], ["render", "-o", "{out}"],
                                     ["export", "--pnml", "-o", "-"], ["run"]])
def test_a_graph_file_that_exits_or_interrupts_is_bad_input(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], body: str,
        command: list[str]) -> None:
    path = tmp_path / "exits.py"
    path.write_text(body)
    out = tmp_path / "x.dot"
    assert main([command[0], str(path), *(a.format(out=out) for a in command[1:])]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"petriflow {command[0]}: error: cannot import {str(path)!r} (line ")
    assert "petriflow/" not in err and not out.exists()


def _failing(error: BaseException) -> object:
    def run(args: object) -> int:
        raise error
    return run


@pytest.mark.parametrize(("error", "status", "message"), [
    (ZeroDivisionError("oops"), 70, "petriflow info: internal error (a bug of petriflow"),
    (KeyboardInterrupt(), 130, "petriflow info: interrupted"),
    (MemoryError(), 3, "petriflow info: cannot compute: ran out of memory"),
    (SystemExit(4), 2, "petriflow info: error: the graph's code exits (sys.exit(4))"),
    (PetriflowError("named"), 2, "petriflow info: error: named"),
    (IsADirectoryError(21, "Is a directory"), 2, "petriflow info: error: [Errno 21]"),
])
def test_every_ending_of_a_command_has_its_status(
        pnml: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
        error: BaseException, status: int, message: str) -> None:
    import petriflow.cli._info as info

    monkeypatch.setattr(info, "run", _failing(error))
    assert main(["info", str(pnml)]) == status
    err = capsys.readouterr().err
    assert err.startswith(message)
    if status == 70:
        assert "Traceback (most recent call last):" in err and "ZeroDivisionError: oops" in err
        assert err.rstrip().endswith("please report it, with the command line and its input "
                                     "files, at the project's issue tracker")
    else:
        assert "Traceback" not in err and err.count("\n") == 1


@pytest.mark.parametrize("argv", [["--help"], ["check", "--help"], ["--version"]])
def test_help_and_version_return_0(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 0
    assert capsys.readouterr().out


def test_refused_arguments_are_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "g.py", "--duration", "nan"]) == 2
    assert capsys.readouterr().err == (
        "petriflow run: error: argument --duration: 'nan' is not a number of seconds; give a "
        "finite number >= 0 and <= 9223372036 (see 'petriflow run --help')\n")


def test_a_closed_output_pipe_ends_quietly(pnml: Path) -> None:
    # what `petriflow info net.pnml | head -0` does: the reader is gone before the output
    code = ("import os, sys\nr, w = os.pipe()\nos.close(r)\nos.dup2(w, 1)\n"
            "from petriflow.cli import main\nsys.exit(main(['info', sys.argv[1]]))\n")
    done = subprocess.run([sys.executable, "-c", code, str(pnml)], capture_output=True,
                          text=True, cwd=REPO_ROOT, timeout=60, check=False)
    assert (done.returncode, done.stderr) == (141, "")


def test_a_render_trace_that_cannot_be_drawn_is_refused_before_the_search(
        pnml: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(pnml), "--render-trace", "trace.txt"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == ("petriflow check: error: --render-trace 'trace.txt': give a "
                                 "file ending in .pdf, .png, .svg, .dot, .gv\n")


def test_a_graph_error_of_a_graph_file_says_where_the_file_made_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "wrong.py"
    path.write_text("from petriflow import Graph\n\ngraph = Graph('g')\ngraph.add(3, 'x')\n")
    assert main(["info", str(path)]) == 2
    assert capsys.readouterr().err == (
        f"petriflow info: error: node 'x': 3 is neither a Node subclass nor a Graph "
        f"[rule: node-type] (raised at {path}:4)\n")
