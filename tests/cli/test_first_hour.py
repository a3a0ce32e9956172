"""The first hour with ``petriflow run``: ``--param``, ``--rate``, a crashing node's
traceback, the profile per handler with its rate, the progress line, and help texts."""

from __future__ import annotations

from pathlib import Path

import pytest

from petriflow.cli import main
from petriflow.cli._run import param_value

GRAPH = '''
from petriflow import Event, Graph, Input, Node, Output, Param
from petriflow.graph import slot


class Source(Node):
    rate = 5.0
    out = Output(int)
    tick = Event(triggered_by="process", always=True)
    gain = Param(1.0, float)

    def process(self):
        self.trigger("tick")
        return int(self.params["gain"] * 10)


class Sink(Node):
    x = Input(int)
    limit = Param(1000, int)
    loud = Param(False, bool)

    def process(self, x):
        self.n = getattr(self, "n", 0) + 1
        if self.n > self.params["limit"]:
            raise ValueError(f"too many, last {x}")
        if self.params["loud"]:
            print("got", x)

    @slot
    def reset(self, value):
        self.n = 0


graph = Graph("demo", level="hfg")
src, sink = graph.add(Source, "src"), graph.add(Sink, "sink")
graph.connect(src.out, sink.x)
graph.connect(src.tick, sink.reset)
'''


@pytest.fixture()
def graph_file(tmp_path: Path) -> Path:
    path = tmp_path / "demo.py"
    path.write_text(GRAPH)
    return path


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["run", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _profile(out: str) -> dict[tuple[str, str], list[str]]:
    lines = out.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("node "))
    rows: dict[tuple[str, str], list[str]] = {}
    node = ""
    for line in lines[start + 1:]:
        cells = line.split()
        if line[0] != " ":
            node, cells = cells[0], cells[1:]
        handler = " ".join(cells[:2]) if cells[0] == "slot" else cells[0]
        rows[(node, handler)] = cells[2:] if cells[0] == "slot" else cells[1:]
    return rows


def test_the_profile_keeps_process_and_slot_runs_apart_with_their_rate(
        graph_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, str(graph_file), "--sim-clock", "--duration", "2")
    assert code == 0
    assert out.splitlines()[1].split() == ["node", "handler", "runs", "Hz", "total", "ms",
                                          "mean", "ms", "max", "ms", "errors"]
    rows = _profile(out)
    assert set(rows) == {("src", "process"), ("sink", "process"), ("sink", "slot reset")}
    runs, hz = int(rows[("src", "process")][0]), float(rows[("src", "process")][1])
    assert runs in (10, 11) and hz == pytest.approx(runs / 2)  # 5 Hz for 2 s simulated
    assert int(rows[("sink", "slot reset")][0]) >= 9
    assert "2.000 s simulated" in out.splitlines()[0]


def test_rate_and_param_change_the_run(graph_file: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, str(graph_file), "--sim-clock", "--duration", "1",
                        "--rate", "src=20", "--param", "sink.loud=yes",
                        "--param", "src.gain=2.5")
    assert code == 0
    assert out.count("got 25") >= 19  # src at 20 Hz, its gain 2.5, sink printing
    assert float(_profile(out)[("src", "process")][1]) >= 19


@pytest.mark.parametrize("argv, message", [
    (["--param", "sink.limit=2.5"], "node 'sink': parameter 'limit' is declared int, got 2.5 "
                                    "(float); give a int [rule: param-type]"),
    (["--param", "sink.loud=maybe"], "parameter 'loud' is declared bool, got 'maybe' (str)"),
    (["--param", "sink.nope=1"], "node 'sink' has no parameter 'nope'; its parameters are: "
                                 "limit, loud"),
    (["--param", "sinklimit"], "argument --param: 'sinklimit' is not NODE.NAME=VALUE"),
    (["--rate", "src=0"], "argument --rate: 'src=0' is not NODE=HZ with a rate > 0"),
    (["--rate", "nobody=3"], "nobody"),
])
def test_bad_params_and_rates_are_refused_before_the_run(
        graph_file: Path, argv: list[str], message: str,
        capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = _run(capsys, str(graph_file), "--sim-clock", "--duration", "1", *argv)
    assert code == 2 and message in err and "firings" not in out


def test_a_crashing_node_shows_its_traceback_and_the_run_failed(
        graph_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = _run(capsys, str(graph_file), "--sim-clock", "--duration", "5",
                          "--param", "sink.limit=0")
    assert code == 1
    assert "petriflow run: node failed: node 'sink' raised in process: ValueError" in err
    assert "Traceback of the node (most recent call last):" in err
    line = GRAPH.splitlines().index('            raise ValueError(f"too many, last {x}")') + 1
    assert f'File "{graph_file}", line {line}, in process' in err
    assert 'raise ValueError(f"too many, last {x}")' in err
    assert "petriflow/runtime" not in err  # the node's frames, not the runtime's
    assert "(failed)" in out.splitlines()[0] and "interrupted" not in out


def test_the_progress_line_shows_simulated_time_and_the_real_time_factor(
        graph_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(capsys, str(graph_file), "--sim-clock", "--duration", "3",
                        "--progress")
    assert code == 0
    last = err.strip().split("\r")[-1]
    assert last.startswith("demo: ") and "t = 3.0 s (" in last and "x real time)" in last


def test_param_values_are_read_as_their_declared_type() -> None:
    assert param_value("7", int) == 7 and param_value("7", float) == 7.0
    assert param_value("7", str) == "7" and param_value("off", bool) is False
    assert param_value("[1, 2]", list[int]) == [1, 2]
    assert param_value("hello", object) == "hello"
    assert param_value("2.5", int) == 2.5  # for check_param to refuse as a float


@pytest.mark.parametrize("command", ["check", "info", "export", "render"])
def test_help_says_graph_files_work(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "a graph file (.py: its module-level graph" in text and "or a .pnml net" in text
    assert "FILE a .pnml file" not in text
