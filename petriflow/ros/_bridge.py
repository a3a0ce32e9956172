"""Message definitions for dora's ROS 2 bridge, from rosbags' type store.

dora's bridge (``dora.Ros2Context``, pure-Rust DDS) needs no ROS installation, only the
``.msg`` definitions of the types it publishes, found under ``$AMENT_PREFIX_PATH/share/
<package>/msg``.  :func:`write_ament_prefix` writes them for the types a graph uses (and the
types those nest), so ``AMENT_PREFIX_PATH=<folder>`` is all a machine without ROS needs.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

from petriflow.ros._types import DEFAULT_STORE, typestore

__all__ = ["write_ament_prefix"]

_SEPARATOR = "\n" + "=" * 80 + "\n"


def write_ament_prefix(folder: str | Path, types: Iterable[str],
                       store: str = DEFAULT_STORE) -> list[str]:
    """Write the ``.msg`` files of ``types`` (``"sensor_msgs/msg/LaserScan"``, ...) and of
    every type they nest under ``folder``; returns the types written.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     write_ament_prefix(d, ["std_msgs/msg/Header"])
    ['std_msgs/msg/Header', 'builtin_interfaces/msg/Time']
    """
    ts = typestore(store)
    root = Path(folder)
    written: list[str] = []
    todo = list(types)
    while todo:
        name = todo.pop(0)
        if name in written:
            continue
        text, _ = ts.generate_msgdef(name)
        own, *nested = text.split(_SEPARATOR)
        for block in nested:
            # rosbags heads each nested definition with "MSG: pkg/Type"
            head = block.splitlines()[0].removeprefix("MSG: ").strip()
            pkg, typ = head.split("/")
            todo.append(f"{pkg}/msg/{typ}")
        # rosbags writes ROS 1's builtin names; ROS 2's parsers want the interface types
        own, times = re.subn(r"^time ", "builtin_interfaces/Time ", own, flags=re.M)
        own, durations = re.subn(r"^duration ", "builtin_interfaces/Duration ", own,
                                 flags=re.M)
        todo += ["builtin_interfaces/msg/Time"] * bool(times)
        todo += ["builtin_interfaces/msg/Duration"] * bool(durations)
        pkg, _, typ = name.split("/")
        folder_msg = root / "share" / pkg / "msg"
        folder_msg.mkdir(parents=True, exist_ok=True)
        (folder_msg / f"{typ}.msg").write_text(own.rstrip("\n") + "\n", encoding="utf-8")
        package = root / "share" / pkg / "package.xml"
        if not package.exists():
            package.write_text(f"<package format=\"3\"><name>{pkg}</name></package>\n",
                               encoding="utf-8")
        written.append(name)
    return written
