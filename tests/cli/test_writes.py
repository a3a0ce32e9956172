"""No command writes anywhere but the output it was given (issue 13).

Each command runs on copies of its inputs in a folder of their own, with Python free to
write bytecode; afterwards the folder holds the inputs and the outputs named, nothing else.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from petriflow.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

@pytest.fixture
def folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setattr(sys, "dont_write_bytecode", False)
    monkeypatch.chdir(tmp_path)
    # the graph file imports a neighbour: Python would cache the bytecode of both
    (tmp_path / "fig.py").write_text((EXAMPLES / "figure_3_17.py").read_text(encoding="utf-8")
                                     + "\nfrom helper_of_fig import VALUE\n", encoding="utf-8")
    (tmp_path / "helper_of_fig.py").write_text("VALUE = 1\n", encoding="utf-8")
    return tmp_path


def _files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


@pytest.mark.parametrize(("argv", "outputs"), [
    (["render", "fig.py", "-o", "out/g.dot"], {"out/g.dot"}),
    (["render", "fig.py", "--net", "-o", "out/n.dot"], {"out/n.dot"}),
    (["export", "fig.py", "--pnml", "-o", "out/n.pnml"], {"out/n.pnml"}),
    (["export", "fig.py", "--promela", "-o", "out/n.pml"], {"out/n.pml"}),
    (["check", "fig.py", "--prune", "relay", "--render-trace", "out/dead.dot"],
     {"out/dead.dot"}),
    (["run", "fig.py", "--steps", "50", "--sim-clock", "--record", "out/run.json"],
     {"out/run.json"}),
    (["info", "fig.py"], set()),
])
def test_a_command_writes_its_outputs_only(folder: Path, argv: list[str],
                                           outputs: set[str]) -> None:
    (folder / "out").mkdir()
    before = _files(folder)
    assert main(argv) in (0, 1)
    assert _files(folder) - before == outputs


def test_a_failing_render_writes_nothing(folder: Path) -> None:
    (folder / "two.py").write_text(
        "from fig import graph\ngraphs = {'a': graph, 'b': graph}\n", encoding="utf-8")
    before = _files(folder)
    assert main(["render", "two.py", "-o", "g.unknown"]) == 2
    assert _files(folder) == before


def test_graph_names_that_are_no_file_names_are_made_portable(
        folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # two distinct graphs (the same one twice counts once)
    (folder / "two.py").write_text(
        "import runpy\nfrom pathlib import Path\n"
        "fig = str(Path(__file__).with_name('fig.py'))\n"
        "graphs = {'a/b': runpy.run_path(fig)['graph'], '../up': runpy.run_path(fig)['graph']}\n",
        encoding="utf-8")
    assert main(["check", "two.py", "--prune", "relay", "--render-trace", "d.dot"]) == 1
    err = capsys.readouterr().err
    assert "net 'a/b' into d-a_b.dot" in err and "net '../up' into d-_up.dot" in err
    assert (folder / "d-a_b.dot").is_file() and (folder / "d-_up.dot").is_file()
    assert not (folder.parent / "up.dot").exists()


@pytest.mark.parametrize(("argv", "outputs"), [
    (["render", "fig.py", "-o", "out/g.svg"], {"out/g.svg"}),
    (["render", "fig.py", "--net", "-o", "out/n.png"], {"out/n.png"}),
    (["check", "fig.py", "--prune", "relay", "--render-trace", "out/dead.pdf"],
     {"out/dead.pdf"}),
])
def test_graphviz_leaves_no_source_files_beside_the_drawing(
        folder: Path, requires_dot: str, argv: list[str], outputs: set[str]) -> None:
    (folder / "out").mkdir()
    before = _files(folder)
    assert main(argv) in (0, 1)
    assert _files(folder) - before == outputs
