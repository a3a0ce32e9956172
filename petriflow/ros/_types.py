"""ROS 2 message types as port types, from rosbags' type store (no ROS installation)."""

from __future__ import annotations

from functools import cache
from typing import Any

from petriflow.errors import GraphError

__all__ = ["ros_type", "typestore"]

#: the ROS 2 distribution whose message definitions petriflow uses by default
DEFAULT_STORE = "ros2_humble"


@cache
def typestore(store: str = DEFAULT_STORE) -> Any:
    """rosbags' type store of the ROS 2 distribution ``store`` (``"ros2_humble"``,
    ``"ros2_jazzy"``, ...), with its standard message definitions.

    >>> "sensor_msgs/msg/LaserScan" in typestore().types
    True
    """
    from rosbags.typesys import Stores, get_typestore

    try:
        which = Stores(store)
    except ValueError:
        names = ", ".join(s.value for s in Stores if s.value.startswith("ros2"))
        raise GraphError(f"no ROS type store {store!r}; rosbags has: {names}") from None
    return get_typestore(which)


def ros_type(name: str, store: str = DEFAULT_STORE) -> type:
    """The message class of ROS 2 type ``name`` (``"sensor_msgs/msg/LaserScan"``), usable
    as a port type: a port of it takes only messages of that type.

    >>> LaserScan = ros_type("sensor_msgs/msg/LaserScan")
    >>> LaserScan.__msgtype__
    'sensor_msgs/msg/LaserScan'
    >>> ros_type("sensor_msgs/msg/Nope")
    Traceback (most recent call last):
    ...
    petriflow.errors.GraphError: ROS type store 'ros2_humble' has no message type \
'sensor_msgs/msg/Nope'; sensor_msgs has: BatteryState, CameraInfo, ChannelFloat32, \
CompressedImage, FluidPressure, Illuminance, Image, Imu, JointState, Joy, JoyFeedback, \
JoyFeedbackArray, LaserEcho, LaserScan, MagneticField, MultiDOFJointState, \
MultiEchoLaserScan, NavSatFix, NavSatStatus, PointCloud, PointCloud2, PointField, Range, \
RegionOfInterest, RelativeHumidity, Temperature, TimeReference
    """
    types = typestore(store).types
    if name not in types:
        package = name.split("/", 1)[0]
        near = sorted(t.rsplit("/", 1)[-1] for t in types if t.startswith(f"{package}/msg/"))
        hint = f"; {package} has: {', '.join(near)}" if near else \
            "; give package/msg/Type, as in sensor_msgs/msg/LaserScan"
        raise GraphError(f"ROS type store {store!r} has no message type {name!r}{hint}")
    cls: type = types[name]
    return cls
