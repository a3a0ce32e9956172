"""ROS 2 data in and out of a graph without a ROS installation, through rosbags.

:func:`ros_type` gives the message class of a ROS 2 type from rosbags' type store, for
ports (``Input(ros_type("sensor_msgs/msg/LaserScan"))``) that the runtime checks like any
port type; :func:`bag_source` plays a topic of a rosbag2 (sqlite3 or MCAP) into a graph,
and :class:`BagRecorder` records connections to a new bag.  :func:`write_ament_prefix`
writes the message definitions dora's ROS 2 bridge needs for live topics.

>>> LaserScan = ros_type("sensor_msgs/msg/LaserScan")
>>> LaserScan.__name__
'sensor_msgs__msg__LaserScan'
"""

from petriflow.ros._bag import BagRecorder, bag_source, bag_topics
from petriflow.ros._bridge import write_ament_prefix
from petriflow.ros._types import ros_type, typestore

__all__ = ["BagRecorder", "bag_source", "bag_topics", "ros_type", "typestore",
           "write_ament_prefix"]
