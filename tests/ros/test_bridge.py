"""Live ROS 2 topics through dora's ROS 2 bridge, with definitions from rosbags only."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

pytest.importorskip("rosbags", reason="rosbags is not installed (pip install -e '.[ros]'; "
                    ".ci/run installs it)")

from petriflow.ros import ros_type, typestore, write_ament_prefix
from tests.deploy.conftest import NO_DORA, has_dora

#: publishes the scan (JSON on stdin) on /scan through dora's bridge, subscribes to it in
#: the same process, prints what came back (the bridge is a DDS participant: no ROS here)
ROUND_TRIP = textwrap.dedent('''
    import json, sys, time, warnings
    import pyarrow as pa
    import dora
    warnings.simplefilter("ignore")
    scan = json.load(sys.stdin)
    f32 = pa.float32()
    ty = pa.struct([("header", pa.struct([("stamp", pa.struct([("sec", pa.int32()),
                    ("nanosec", pa.uint32())])), ("frame_id", pa.string())])),
                    *[(k, f32) for k in ("angle_min", "angle_max", "angle_increment",
                      "time_increment", "scan_time", "range_min", "range_max")],
                    ("ranges", pa.list_(f32)), ("intensities", pa.list_(f32))])
    ctx = dora.Ros2Context()
    node = ctx.new_node("petriflow_test", "/petriflow", dora.Ros2NodeOptions(rosout=False))
    topic = node.create_topic("/scan", "sensor_msgs/LaserScan",
                              dora.Ros2QosPolicies(reliable=True, max_blocking_time=0.1))
    pub, sub = node.create_publisher(topic), node.create_subscription(topic)
    for _ in range(100):
        pub.publish(pa.array([scan], type=ty))
        got = sub.next()
        if got is not None:
            print(json.dumps(got.to_pylist()[0]))
            break
        time.sleep(0.05)
''')


@pytest.mark.skipif(not has_dora(), reason=NO_DORA)
def test_a_scan_survives_dora_s_ros2_bridge_as_rosbags_decodes_it(tmp_path):
    assert write_ament_prefix(tmp_path, ["sensor_msgs/msg/LaserScan"]) == [
        "sensor_msgs/msg/LaserScan", "std_msgs/msg/Header", "builtin_interfaces/msg/Time"]
    LaserScan = ros_type("sensor_msgs/msg/LaserScan")
    Header, Time = ros_type("std_msgs/msg/Header"), ros_type("builtin_interfaces/msg/Time")
    ranges = np.array([0.25, 1.5, 3.0, 29.5], np.float32)
    scan = LaserScan(header=Header(stamp=Time(sec=7, nanosec=250), frame_id="laser"),
                     angle_min=-1.5, angle_max=1.5, angle_increment=0.75, time_increment=0.0,
                     scan_time=0.1, range_min=0.2, range_max=30.0, ranges=ranges,
                     intensities=np.zeros(0, np.float32))
    # what rosbags' own CDR serialiser makes of the scan, decoded again
    store = typestore()
    reference = store.deserialize_cdr(store.serialize_cdr(scan, LaserScan.__msgtype__),
                                      LaserScan.__msgtype__)
    sent = {"header": {"stamp": {"sec": 7, "nanosec": 250}, "frame_id": "laser"},
            "angle_min": -1.5, "angle_max": 1.5, "angle_increment": 0.75,
            "time_increment": 0.0, "scan_time": 0.1, "range_min": 0.2, "range_max": 30.0,
            "ranges": ranges.tolist(), "intensities": []}
    done = subprocess.run([sys.executable, "-c", ROUND_TRIP], input=json.dumps(sent),
                          capture_output=True, text=True, timeout=60, check=False,
                          env={**os.environ, "AMENT_PREFIX_PATH": str(tmp_path)})
    assert done.returncode == 0 and done.stdout.strip(), done.stderr[-2000:]
    back = json.loads(done.stdout)
    assert back["header"] == {"stamp": {"sec": reference.header.stamp.sec,
                                        "nanosec": reference.header.stamp.nanosec},
                              "frame_id": reference.header.frame_id}
    np.testing.assert_array_equal(np.array(back["ranges"], np.float32), reference.ranges)
    for field in ("angle_min", "angle_max", "angle_increment", "scan_time", "range_min",
                  "range_max"):
        assert np.float32(back[field]) == np.float32(getattr(reference, field))
