"""``petriflow run``: the command-line face of the runtime (``petriflow/cli/_run.py``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from petriflow.cli import main
from petriflow.compile import compile_graph
from petriflow.graph import load_graphs
from petriflow.runtime import load_record, replay

GRAPH_FILE = '''
from petriflow import Graph, Node, Output, Input, node

@node
def count() -> int:
    return 1

class Picky(Node):
    x = Input(int)
    out = Output(int)
    def process(self, x):
        return None

@node
def show(x: int) -> None: ...

graph = Graph("demo")
graph.connect(graph.add(count, "count").out, graph.add(show, "show").x)
bad = Graph("bad")
bad.connect(bad.add(count, "count").out, bad.add(Picky, "picky").x)
bad.connect(bad.handle("picky").out, bad.add(show, "show").x)
graphs = [graph, bad]
'''


@pytest.fixture()
def graph_file(tmp_path: Path) -> Path:
    path = tmp_path / "demo_graphs.py"
    path.write_text(GRAPH_FILE)
    return path


def test_run_prints_a_profile_and_writes_a_record_that_replays(
        graph_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    record = tmp_path / "run.json"
    code = main(["run", str(graph_file), "--graph", "demo", "--steps", "400", "--seed", "3",
                 "--record", str(record), "--progress"])
    out, err = capsys.readouterr()
    assert code == 0
    assert "graph 'demo': 400 firings" in out and "step limit reached" in out
    header, *rows = out.splitlines()[1:]
    assert header.split() == ["node", "handler", "runs", "Hz", "total", "ms", "mean", "ms",
                              "max", "ms", "errors"]
    assert {r.split()[0] for r in rows} == {"count", "show"}
    assert "demo: 400 firings" in err  # the progress line
    graph = dict(load_graphs(graph_file))["demo"]
    assert len(replay(compile_graph(graph, colours=True), load_record(record))) > 0


def test_run_reports_a_node_that_breaks_its_contract_with_exit_status_1(
        graph_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", str(graph_file), "--graph", "bad", "--steps", "400"])
    out, err = capsys.readouterr()
    assert code == 1
    assert "node failed: node 'picky' sent no message on output 'out'" in err
    assert "contract in node 'picky'" in out
    assert main(["run", str(graph_file), "--graph", "bad", "--steps", "400",
                 "--on-error", "disable", "--duration", "0.2", "--sim-clock"]) == 0
    assert "(disabled)" in capsys.readouterr().out


def test_run_refuses_what_it_cannot_run(graph_file: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", str(graph_file), "--steps", "10"]) == 2
    assert "defines 2 graphs (demo, bad); choose one with --graph" in capsys.readouterr().err
    assert main(["run", str(graph_file), "--graph", "nope"]) == 2
    assert "no graph 'nope'; its graphs are: demo, bad" in capsys.readouterr().err
    assert main(["run", str(graph_file), "--graph", "demo", "--steps", "-1"]) == 2
    assert main(["run", "missing.py"]) == 2
    assert "no such file" in capsys.readouterr().err
