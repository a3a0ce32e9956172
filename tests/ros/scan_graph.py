"""A deployed scan filter: the bag named by ``PETRIFLOW_TEST_BAG`` played through a filter
and recorded to ``PETRIFLOW_TEST_BAG_OUT`` (parts: the robot plays and filters, the base
records)."""

from __future__ import annotations

import os

import numpy as np

from petriflow.graph import Graph, Input, Node, Output
from petriflow.ros import BagRecorder, bag_source, ros_type

LaserScan = ros_type("sensor_msgs/msg/LaserScan")


class Clip(Node):
    """Ranges outside [range_min, range_max] become NaN."""

    scan = Input(LaserScan)
    out = Output(LaserScan)

    def process(self, scan):
        ranges = scan.ranges.copy()
        ranges[(ranges < scan.range_min) | (ranges > scan.range_max)] = np.nan
        scan.ranges = ranges
        return scan


recorder = BagRecorder(os.environ["PETRIFLOW_TEST_BAG_OUT"])
graph = Graph("scan_filter")
player = graph.add(bag_source(os.environ["PETRIFLOW_TEST_BAG"], "/scan"), "player")
clip = graph.add(Clip, "clip")
sink = graph.add(recorder.sink("/scan_clipped", "sensor_msgs/msg/LaserScan"), "recorder")
graph.connect(player.out, clip.scan)
graph.connect(clip.out, sink.msg)
parts = {"robot": ["player", "clip"], "base": ["recorder"]}
