"""rosbag2 files (sqlite3 or MCAP) into and out of a graph, through rosbags.

:func:`bag_source` makes a source node type that plays one topic of a bag: each run of it
publishes the next message, decoded from its CDR bytes by rosbags' type store, at the rate
it was recorded (``realtime=True``) or as fast as the graph takes them; after the last
message it publishes ``⊥``.  :class:`BagRecorder` writes what sink nodes take to a new
bag that ROS 2 tools and Foxglove open (rosbag2 version 8, ``cdr`` serialisation).  Both
open their bag when their node first runs, never at import: a deployed graph file is
imported by every part, and only the part that runs the node touches the bag.
"""

from __future__ import annotations

import atexit
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from petriflow.errors import GraphError
from petriflow.graph import Input, Node, Output
from petriflow.ros._types import DEFAULT_STORE, ros_type, typestore

__all__ = ["BagRecorder", "bag_source", "bag_topics"]

_STORAGE = ("sqlite3", "mcap")


def bag_topics(path: str | Path) -> dict[str, tuple[str, int]]:
    """``{topic: (message type, message count)}`` of the bag at ``path``."""
    from rosbags.rosbag2 import Reader

    path = Path(path)
    if not path.exists():
        raise GraphError(f"no rosbag2 at {str(path)!r}")
    with Reader(path) as reader:
        return {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}


def bag_source(path: str | Path, topic: str, *, realtime: bool = False,
               store: str = DEFAULT_STORE) -> type[Node]:
    """A source node type playing ``topic`` of the rosbag2 at ``path`` on its output ``out``
    (typed by the topic's ROS message type).

    Raises :class:`~petriflow.errors.GraphError` naming the topic and the bag's topics
    when the bag has no such topic.
    """
    topics = bag_topics(path)
    if topic not in topics:
        raise GraphError(f"bag {str(path)!r} has no topic {topic!r}; its topics are: "
                         f"{', '.join(topics) or '(none)'}")
    msgtype = topics[topic][0]
    tp = ros_type(msgtype, store)
    bag = Path(path)

    def __init__(self: Any, **params: Any) -> None:
        Node.__init__(self, **params)
        # the bag's message stream, and (wall time, stamp) of its first message
        self._messages = None
        self._start = None

    def messages(self: Any) -> Iterator[tuple[int, bytes]]:
        from rosbags.rosbag2 import Reader

        with Reader(bag) as reader:
            wanted = [c for c in reader.connections if c.topic == topic]
            for _, stamp, data in reader.messages(connections=wanted):
                yield stamp, data

    def process(self: Any) -> Any:
        if self._messages is None:
            self._messages = messages(self)
        item = next(self._messages, None)
        if item is None:
            return None
        stamp, data = item
        if realtime:
            if self._start is None:
                self._start = (time.monotonic(), stamp)
            due = self._start[0] + (stamp - self._start[1]) / 1e9
            pause = due - time.monotonic()
            if pause > 0:
                time.sleep(pause)
        return typestore(store).deserialize_cdr(data, msgtype)

    name = f"BagSource[{topic}]"
    return type(name, (Node,), {"__init__": __init__, "process": process,
                                "out": Output(tp, emits="maybe"),
                                "__doc__": f"Plays {topic} ({msgtype}) of {bag}.",
                                "__module__": __name__})


class BagRecorder:
    """A rosbag2 being written: :meth:`sink` makes a sink node type per topic.

    The bag is created at the first message and closed by :meth:`close` (or as a context
    manager, or when the process exits); ``storage`` is ``"sqlite3"`` or ``"mcap"``.
    """

    def __init__(self, path: str | Path, *, storage: str = "sqlite3",
                 store: str = DEFAULT_STORE) -> None:
        if storage not in _STORAGE:
            raise GraphError(f"storage {storage!r} is unknown; use one of: "
                             f"{', '.join(_STORAGE)}")
        self.path = Path(path)
        self.storage = storage
        self.store = store
        self._writer: Any = None
        self._connections: dict[str, Any] = {}
        self._types: dict[str, str] = {}
        self.written = 0

    def sink(self, topic: str, msgtype: str) -> type[Node]:
        """A sink node type whose input ``msg`` (of ROS type ``msgtype``) is written to
        ``topic``, stamped with the message's header time (or the wall clock)."""
        if self._types.get(topic, msgtype) != msgtype:
            raise GraphError(f"topic {topic!r} is {self._types[topic]} in bag "
                             f"{str(self.path)!r}, not {msgtype}")
        self._types[topic] = msgtype
        tp = ros_type(msgtype, self.store)
        recorder = self

        def process(self: Any, msg: Any) -> None:
            recorder.write(topic, msg)

        return type(f"BagSink[{topic}]", (Node,), {
            "process": process, "msg": Input(tp),
            "__doc__": f"Records {topic} ({msgtype}) into {self.path}.",
            "__module__": __name__})

    def write(self, topic: str, msg: Any) -> None:
        """Write ``msg`` on ``topic`` (declared by :meth:`sink`)."""
        if self._writer is None:
            from rosbags.rosbag2 import StoragePlugin, Writer

            plugin = StoragePlugin.MCAP if self.storage == "mcap" else StoragePlugin.SQLITE3
            self._writer = Writer(self.path, version=8, storage_plugin=plugin)
            self._writer.open()
            atexit.register(self.close)
        if topic not in self._connections:
            self._connections[topic] = self._writer.add_connection(
                topic, self._types[topic], typestore=typestore(self.store))
        header = getattr(msg, "header", None)
        stamp = getattr(header, "stamp", None)
        when = stamp.sec * 1_000_000_000 + stamp.nanosec if stamp is not None \
            else time.time_ns()
        data = typestore(self.store).serialize_cdr(msg, self._types[topic])
        self._writer.write(self._connections[topic], when, data)
        self.written += 1

    def close(self) -> None:
        """Finish the bag (its metadata); a bag with no message is never created."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
            atexit.unregister(self.close)

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
