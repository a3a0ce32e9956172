"""Streamed records (``petriflow-record/2``): written as the run goes, replayed chunk by chunk,
and refused with the file and the part at fault when damaged or cut off."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from petriflow.cli import main
from petriflow.errors import RecordError, ReplayError, RunError
from petriflow.graph import Graph, Node, Output
from petriflow.nets import Net
from petriflow.runtime import (
    Record,
    RecordFile,
    RecordWriter,
    Runtime,
    Segment,
    SimClock,
    load_record,
    open_record,
    replay,
)
from petriflow.runtime._stream import CHUNK, MAGIC
from tests.common_nodes import Collect, Counter
from tests.runtime.test_runtime import _live_graph, activity_chain

NET = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
                    initial={"a": 1}, name="flip")
GO, BACK = NET.transition_id("go"), NET.transition_id("back")


def _chain() -> Graph:
    g = Graph("chain")
    g.connect(g.add(Counter, "src").out, g.add(Collect, "col").x)
    return g


def _written(path: Path, firings: list[int], *, chunk: int = CHUNK, end: dict[str, int]
             | None = None, close: bool = True) -> RecordWriter:
    writer = RecordWriter(path, chunk=chunk)
    writer.begin(NET, None, "start")
    writer.extend(firings)
    if close:
        writer.close(end if end is not None else {"a": 1} if len(firings) % 2 == 0
                     else {"b": 1})
    return writer


# -- the runtime streams what it keeps in memory otherwise -----------------------------

@pytest.mark.parametrize("scheduler", ["sequential", "threaded"])
def test_a_streamed_record_is_the_in_memory_record_of_the_same_run(
        tmp_path: Path, scheduler: str) -> None:
    path = tmp_path / "run.pfr"
    kept = Runtime(_chain(), seed=3, clock=SimClock(), scheduler=scheduler)  # type: ignore[arg-type]
    streamed = Runtime(_chain(), seed=3, clock=SimClock(), scheduler=scheduler,  # type: ignore[arg-type]
                       record=path)
    with kept, streamed:
        for rt in (kept, streamed):
            rt.run(steps=CHUNK + 5000)  # more than a chunk
        assert isinstance(streamed.record, RecordFile)
        assert replay(streamed.nets, streamed.record) == streamed.marking
    memory = kept.record
    assert isinstance(memory, Record)
    on_disk = open_record(path)
    assert on_disk.complete and len(on_disk.heads[0].chunks) >= 2
    if scheduler == "sequential":  # the seeded choice makes the same run
        assert load_record(path) == memory
    assert replay(streamed.nets, on_disk) == streamed.marking
    assert path.stat().st_size < 2 * streamed.steps


def test_graph_changes_and_activity_resets_stream_as_segments(tmp_path: Path) -> None:
    path = tmp_path / "live.pfr"
    with Runtime(_live_graph(False), seed=1, record=path) as rt:
        for i in range(12):
            rt.run(steps=40)
            try:
                rt.change(_live_graph(i % 2 == 0))
            except Exception as error:  # a change in the middle of an iteration waits
                assert "middle of an iteration" in str(error)
        rt.run(steps=100)
        live = rt.record
        assert replay(rt.nets, live) == rt.marking
    record = open_record(path)
    assert len(record.heads) == len(rt.nets) > 1
    assert {h.reason for h in record.heads[1:]} == {"change"}
    assert replay(rt.nets, record) == rt.marking
    path = tmp_path / "reset.pfr"
    with Runtime(activity_chain(), seed=0, record=path) as rt:
        rt.run(steps=120)
        rt.reset_activity()
        rt.run(steps=100)
    record = open_record(path)
    assert [h.reason for h in record.heads] == ["start", "reset-activity"]
    assert replay(rt.net, record) == rt.marking == replay(rt.net, load_record(path))


class Flaky(Node):
    out = Output(int)

    def process(self) -> int:
        raise ValueError("sensor gone")


def test_incidents_are_streamed_and_a_closed_record_goes_on_after_another_run(
        tmp_path: Path) -> None:
    g = Graph("flaky")
    g.connect(g.add(Flaky, "f").out, g.add(Collect, "col").x)
    g.connect(g.add(Counter, "src").out, g.add(Collect, "col2").x)
    path = tmp_path / "flaky.pfr"
    rt = Runtime(g, on_error="disable", record=path, seed=0)
    rt.run(steps=50)
    rt.close()
    first = open_record(path)
    assert first.complete and len(first.incidents) == 1 and "sensor gone" in first.incidents[0]
    rt.run(steps=50)  # the record was closed: the run writes on where it stopped
    rt.close()
    again = open_record(path)
    assert again.complete and again.heads[0].firings == rt.steps == 100
    assert again.incidents == first.incidents
    assert replay(rt.net, again) == rt.marking


def test_a_runtime_that_cannot_start_leaves_no_record(tmp_path: Path) -> None:
    path = tmp_path / "never.pfr"
    with pytest.raises(RunError, match="has no node 'ghost'"):
        Runtime(_chain(), rates={"ghost": 10.0}, record=path)
    assert not path.exists()


def test_memory_stays_bounded_the_file_grows_as_the_run_goes(tmp_path: Path) -> None:
    path = tmp_path / "long.pfr"
    writer = _written(path, [GO, BACK] * (3 * CHUNK), close=False)
    on_disk = open_record(path, partial=True)  # the run is still going
    assert not on_disk.complete
    held = 6 * CHUNK - on_disk.heads[0].firings
    assert 0 <= held < CHUNK  # at most a chunk waits in memory
    writer.flush()
    assert open_record(path, partial=True).heads[0].firings == 6 * CHUNK
    writer.close({"a": 1})
    assert open_record(path).complete


# -- what a crash leaves ---------------------------------------------------------------

def test_a_record_cut_anywhere_is_refused_or_read_up_to_its_last_whole_chunk(
        tmp_path: Path) -> None:
    path = tmp_path / "run.pfr"
    _written(path, [GO, BACK] * 50, chunk=16)
    whole = path.read_bytes()
    cut = tmp_path / "cut.pfr"
    read = set()
    for size in range(len(MAGIC), len(whole)):
        cut.write_bytes(whole[:size])
        with pytest.raises(RecordError) as info:
            open_record(cut)
        assert info.value.file == str(cut) and info.value.element in ("the end", "segments")
        assert "did not close its record" in str(info.value) or "no segment" in \
            str(info.value) or "at least one segment" in str(info.value)
        try:
            partial = open_record(cut, partial=True)
        except RecordError as error:  # cut before the segment began: nothing to read
            assert error.element == "segments"
            continue
        firings = partial.heads[0].firings
        assert firings % 16 == 0 or firings == 100  # whole chunks only
        assert replay(NET, partial) == NET.marking({"a": 1} if firings % 2 == 0 else {"b": 1})
        read.add(firings)
    assert read == {0, 16, 32, 48, 64, 80, 96, 100}


CRASHING = """
import os, signal, sys
from petriflow.graph import Graph
from petriflow.runtime import Runtime, SimClock
sys.path.insert(0, {root!r})
from tests.common_nodes import Collect, Counter
g = Graph("chain")
g.connect(g.add(Counter, "src").out, g.add(Collect, "col").x)
rt = Runtime(g, clock=SimClock(), record={path!r})
rt.run(steps=3 * {chunk} + 1000)
print(rt.steps, flush=True)
os.kill(os.getpid(), signal.SIGKILL)  # no close, no flush, no clean-up: a crash
"""


def test_a_killed_run_leaves_a_record_that_replays_up_to_its_last_chunk(
        tmp_path: Path) -> None:
    path = tmp_path / "crash.pfr"
    root = str(Path(__file__).resolve().parents[2])
    script = CRASHING.format(root=root, path=str(path), chunk=CHUNK)
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(script)], cwd=root,
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": root})
    assert done.returncode == -signal.SIGKILL, done.stderr
    with pytest.raises(RecordError, match="did not close its record"):
        open_record(path)
    record = open_record(path, partial=True)
    # what a crash loses: the firings held back since the last chunk, less than a chunk
    assert int(done.stdout) - CHUNK < record.heads[0].firings <= int(done.stdout)
    net = Runtime(_chain(), record=False).net
    replay(net, record)  # every whole chunk is a run of the net
    assert main(["replay", str(tmp_path / "g.py"), str(path), "--partial"]) == 2  # no file


# -- damage and lies -------------------------------------------------------------------

def test_damaged_files_are_refused_naming_file_and_part(tmp_path: Path) -> None:
    path = tmp_path / "run.pfr"
    _written(path, [GO, BACK] * 40, chunk=16)
    whole = path.read_bytes()
    bad = tmp_path / "bad.pfr"
    first_chunk = open_record(path).heads[0].chunks[0][0]
    cases = {
        b"petriflow-record/3\n" + whole[len(MAGIC):]: ("format", "does not start with"),
        whole[:first_chunk] + bytes([whole[first_chunk] ^ 0xFF]) + whole[first_chunk + 1:]:
            ("frame 2 (firings chunk)", "fails its checksum"),
        whole[:len(MAGIC)] + b"Q" + whole[len(MAGIC) + 1:]: ("frame 0", "of kind b'Q'"),
        whole + whole[len(MAGIC):]: ("the closing frame", "is followed by more frames"),
    }
    for content, (element, message) in cases.items():
        bad.write_bytes(content)
        with pytest.raises(RecordError) as info:
            open_record(bad)
        assert info.value.element == element and message in str(info.value)
        assert str(info.value).startswith(f"{bad}: not a petriflow run record")
    bad.write_bytes(b'{"format": "petriflow-record/1"}')
    with pytest.raises(RecordError, match="does not start with"):
        open_record(bad)


def test_a_record_numbers_transitions_by_name_and_replay_names_the_firing_at_fault(
        tmp_path: Path) -> None:
    other = Net.from_arcs(pre={"back": ["b"], "go": ["a"]}, post={"back": ["a"], "go": ["b"]},
                          initial={"a": 1}, name="flip")  # the same net, other order
    assert other.transition_id("go") != GO
    path = tmp_path / "run.pfr"
    _written(path, [GO, BACK, GO])
    assert replay(other, open_record(path)) == other.marking({"b": 1})
    # a refused firing in a later chunk: the same error as the JSON record's, step counted
    # over the whole record
    _written(path, [GO, BACK] * 20 + [BACK], chunk=16, end={"a": 1})
    as_json = Record((Segment("flip", ("go", "back") * 20 + ("back",)),))
    with pytest.raises(ReplayError) as streamed:
        replay(NET, open_record(path))
    with pytest.raises(ReplayError) as loaded:
        replay(NET, as_json)
    assert str(streamed.value) == f"{path}: {loaded.value}"
    assert (streamed.value.step, streamed.value.transition, streamed.value.element) == \
        (40, "back", "segments[0].firings[40]") == \
        (loaded.value.step, loaded.value.transition, loaded.value.element)
    lacking = Net.from_arcs(pre={"go": ["a"]}, post={"go": ["b"]}, initial={"a": 1},
                            name="flip")
    _written(path, [GO, BACK])
    with pytest.raises(ReplayError, match="step 1 of the record: net 'flip' has no "
                                          "transition 'back'"):
        replay(lacking, open_record(path))
    _written(path, [GO, BACK], end={"b": 1})
    with pytest.raises(ReplayError, match=r"segment 0 ends in \{'a': 1\} but the record "
                                          r"says \{'b': 1\}"):
        replay(NET, open_record(path))


# -- the command line ------------------------------------------------------------------

GRAPH_FILE = '''
from petriflow import Graph, node

@node
def count() -> int:
    return 1

@node
def show(x: int) -> None: ...

graph = Graph("demo")
graph.connect(graph.add(count, "count").out, graph.add(show, "show").x)
'''


def test_petriflow_run_streams_its_record_and_petriflow_replay_checks_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    source, record = tmp_path / "demo.py", tmp_path / "run.pfr"
    source.write_text(GRAPH_FILE)
    assert main(["run", str(source), "--steps", "3000", "--record", str(record)]) == 0
    assert record.read_bytes().startswith(MAGIC)
    capsys.readouterr()
    assert main(["replay", str(source), str(record)]) == 0
    assert "3000 firings in 1 segments replay on the net of graph 'demo'" in \
        capsys.readouterr().out
    wrong = tmp_path / "wrong.json"  # a JSON record (petriflow-record/1) of another run
    wrong.write_text(json.dumps({"format": "petriflow-record/1", "incidents": [],
                                 "segments": [{"net": "demo", "reason": "start",
                                               "firings": ["show/ti[B]"], "start": None,
                                               "end": None}]}))
    assert main(["replay", str(source), str(wrong)]) == 1
    assert "not a run of graph 'demo'" in capsys.readouterr().err
    cut = tmp_path / "cut.pfr"
    cut.write_bytes(record.read_bytes()[:-3])
    assert main(["replay", str(source), str(cut)]) == 2
    assert "did not close its record" in capsys.readouterr().err
    assert main(["replay", str(source), str(cut), "--partial"]) == 0


def test_a_record_file_that_cannot_be_written_fails_before_the_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    source = tmp_path / "demo.py"
    source.write_text(GRAPH_FILE)
    began = time.perf_counter()
    assert main(["run", str(source), "--duration", "30",
                 "--record", str(tmp_path / "no" / "such" / "dir.pfr")]) == 2
    assert time.perf_counter() - began < 20  # refused at once, not after the run
    assert "No such file or directory" in capsys.readouterr().err


# -- every example ---------------------------------------------------------------------

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _example_graphs() -> list[tuple[str, str]]:
    from petriflow.graph import load_graphs

    sys.path.insert(0, str(EXAMPLES))  # the mission examples import their neighbour
    try:
        return [(path.name, name) for path in sorted(EXAMPLES.glob("[!_]*.py"))
                for name, _ in load_graphs(path)]
    finally:
        sys.path.remove(str(EXAMPLES))


@pytest.mark.parametrize(("file", "name"), _example_graphs())
def test_every_example_streams_the_record_it_keeps_and_fire_prefix_agrees_with_fire(
        tmp_path: Path, file: str, name: str) -> None:
    from petriflow.graph import load_graphs
    from petriflow.nets import Marking, fire, fire_prefix

    def graph() -> Graph:
        sys.path.insert(0, str(EXAMPLES))
        try:
            return dict(load_graphs(EXAMPLES / file))[name]
        finally:
            sys.path.remove(str(EXAMPLES))

    path = tmp_path / "run.pfr"
    # some examples are sketches whose stand-in nodes break their contracts: disabled,
    # as incidents of both records
    with Runtime(graph(), seed=5, clock=SimClock(), on_error="disable") as kept, \
            Runtime(graph(), seed=5, clock=SimClock(), on_error="disable",
                    record=path) as streamed:
        kept.run(steps=1500)
        streamed.run(steps=1500)
    memory = kept.record
    assert isinstance(memory, Record) and load_record(path) == memory
    net = kept.net
    ids = [net.transition_index[t] for t in memory.firings]
    marking = Marking(net.initial)
    for t in ids:
        marking = fire(net, marking, t)
    assert fire_prefix(net, net.initial, ids) == (marking, len(ids)) == (kept.marking, len(ids))
    assert replay(net, open_record(path)) == kept.marking
