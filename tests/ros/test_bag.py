"""A LaserScan bag played through a filter and recorded again; ROS port types."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rosbags", reason="rosbags is not installed (pip install -e '.[ros]'; "
                    ".ci/run installs it)")

from petriflow.errors import ContractError, GraphError
from petriflow.graph import Graph, Input, Node, Output
from petriflow.ros import BagRecorder, bag_source, bag_topics, ros_type, typestore
from petriflow.runtime import Runtime

SCAN = "sensor_msgs/msg/LaserScan"
LaserScan = ros_type(SCAN)
Header = ros_type("std_msgs/msg/Header")
Time = ros_type("builtin_interfaces/msg/Time")


def _scan(i: int) -> object:
    rng = np.random.default_rng(i)
    ranges = rng.uniform(0.0, 40.0, 360).astype(np.float32)
    return LaserScan(header=Header(stamp=Time(sec=i // 10, nanosec=(i % 10) * 100_000_000),
                                   frame_id="laser"),
                     angle_min=-np.pi, angle_max=np.pi, angle_increment=2 * np.pi / 360,
                     time_increment=0.0, scan_time=0.1, range_min=0.5, range_max=30.0,
                     ranges=ranges, intensities=np.zeros(0, np.float32))


def _make_bag(path, count, storage="sqlite3"):
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    store = typestore()
    with Writer(path, version=8, storage_plugin=plugin) as writer:
        conn = writer.add_connection("/scan", SCAN, typestore=store)
        for i in range(count):
            writer.write(conn, i * 100_000_000, store.serialize_cdr(_scan(i), SCAN))


def clip(scan):
    """The filter: ranges outside [range_min, range_max] become NaN (REP 117)."""
    ranges = scan.ranges.copy()
    ranges[(ranges < scan.range_min) | (ranges > scan.range_max)] = np.nan
    return LaserScan(header=scan.header, angle_min=scan.angle_min, angle_max=scan.angle_max,
                     angle_increment=scan.angle_increment, time_increment=scan.time_increment,
                     scan_time=scan.scan_time, range_min=scan.range_min,
                     range_max=scan.range_max, ranges=ranges, intensities=scan.intensities)


class Clip(Node):
    """The graph's filter node."""

    scan = Input(LaserScan)
    out = Output(LaserScan, emits="maybe")

    def process(self, scan):
        return clip(scan)


def _read(path, topic="/scan"):
    from rosbags.rosbag2 import Reader

    store = typestore()
    with Reader(path) as reader:
        return [store.deserialize_cdr(data, c.msgtype)
                for c, _, data in reader.messages() if c.topic == topic]


def _same(a, b):
    assert a.header.stamp.sec == b.header.stamp.sec
    assert a.header.stamp.nanosec == b.header.stamp.nanosec
    assert a.header.frame_id == b.header.frame_id
    assert (a.range_min, a.range_max, a.angle_min) == (b.range_min, b.range_max, b.angle_min)
    np.testing.assert_array_equal(a.ranges, b.ranges)
    np.testing.assert_array_equal(a.intensities, b.intensities)


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_thousand_scans_through_a_filter_are_recorded_filtered(tmp_path, storage):
    bag_in, bag_out = tmp_path / "in", tmp_path / "out"
    _make_bag(bag_in, 1000, storage)
    assert bag_topics(bag_in) == {"/scan": (SCAN, 1000)}
    graph = Graph("scan_filter")
    player = graph.add(bag_source(bag_in, "/scan"), "player")
    filt = graph.add(Clip, "clip")
    with BagRecorder(bag_out, storage=storage) as recorder:
        sink = graph.add(recorder.sink("/scan_clipped", SCAN), "recorder")
        graph.connect(player.out, filt.scan)
        graph.connect(filt.out, sink.msg)
        Runtime(graph).run(steps=40_000)
        assert recorder.written == 1000
    got = _read(bag_out, "/scan_clipped")
    sent = _read(bag_in)
    assert len(got) == len(sent) == 1000
    for out, inp in zip(got, sent, strict=True):
        _same(out, clip(inp))
    assert bag_topics(bag_out) == {"/scan_clipped": (SCAN, 1000)}


def test_a_ros_port_takes_only_its_message_type(tmp_path):
    class Wrong(Node):
        out = Output(LaserScan)

        def process(self):
            return Header(stamp=Time(sec=0, nanosec=0), frame_id="not a scan")

    graph = Graph("wrong")
    w = graph.add(Wrong, "wrong")
    graph.connect(w.out, graph.add(Clip, "clip").scan)
    with pytest.raises(ContractError, match="sensor_msgs__msg__LaserScan"):
        Runtime(graph).run(steps=10)


def test_a_missing_topic_is_named_with_the_bags_topics(tmp_path):
    _make_bag(tmp_path / "in", 3)
    with pytest.raises(GraphError, match="no topic '/scans'; its topics are: /scan"):
        bag_source(tmp_path / "in", "/scans")


def test_realtime_play_keeps_the_recorded_rate(tmp_path):
    _make_bag(tmp_path / "in", 4)
    graph = Graph("play")
    player = graph.add(bag_source(tmp_path / "in", "/scan", realtime=True), "player")
    filt = graph.add(Clip, "clip")
    graph.connect(player.out, filt.scan)
    import time

    began = time.monotonic()
    Runtime(graph).run(steps=60)
    # four messages recorded 0.1 s apart take at least 0.3 s
    assert time.monotonic() - began >= 0.3


@pytest.mark.skipif(not __import__("tests.deploy.conftest", fromlist=["has_dora"]).has_dora(),
                    reason="dora-rs is not installed (pip install -e '.[dora]'; .ci/run "
                    "installs it)")
def test_a_deployed_filter_records_every_scan_filtered(tmp_path, monkeypatch):
    import os
    import subprocess
    import sys

    from tests.conftest import REPO_ROOT
    from tests.deploy.conftest import DoraRun

    # not "out": dora run keeps its logs in the dataflow folder's out/
    bag_in, bag_out = tmp_path / "scans", tmp_path / "clipped"
    _make_bag(bag_in, 100)
    monkeypatch.setenv("PETRIFLOW_TEST_BAG", str(bag_in))
    monkeypatch.setenv("PETRIFLOW_TEST_BAG_OUT", str(bag_out))
    graph_file = REPO_ROOT / "tests" / "ros" / "scan_graph.py"
    dataflow = tmp_path / "dataflow.yml"
    done = subprocess.run(
        [sys.executable, "-m", "petriflow", "deploy", str(graph_file), "-o", str(dataflow),
         "--duration", "12", "--env", f"PYTHONPATH={REPO_ROOT}",
         "--env", f"PETRIFLOW_TEST_BAG={bag_in}", "--env", f"PETRIFLOW_TEST_BAG_OUT={bag_out}"],
        cwd=REPO_ROOT, capture_output=True, text=True, check=False, env=os.environ)
    assert done.returncode == 0, done.stderr
    run = DoraRun(tmp_path)
    try:
        run.start(dataflow)
        assert run.wait(timeout=90) == 0, run.output()[-3000:]
    finally:
        run.stop()
    got, sent = _read(bag_out, "/scan_clipped"), _read(bag_in)
    assert len(got) == len(sent) == 100
    for out, inp in zip(got, sent, strict=True):
        _same(out, clip(inp))
