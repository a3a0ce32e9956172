"""Where a sub-command writes: the output it was given, or one file per net beside it.

``render``, ``export`` and ``check --render-trace`` write ``OUT`` itself for a file with one
net, and ``OUT``'s stem, a dash and the net's name for each of several; nothing else.  Net
names come from the user's files (a ``graphs`` dict key, a PNML ``<name>``) and may hold
``/``, spaces or ``⊥``, so they are made portable here, in one place.
"""

from __future__ import annotations

import re
from pathlib import Path

from petriflow.errors import ExportError

__all__ = ["output_paths"]

_UNSAFE = re.compile(r"[^\w.-]+", re.ASCII)


def output_paths(out: str | Path, names: list[str], option: str = "-o") -> list[Path]:
    """The file each of the nets ``names`` is written to, given the output ``out``.

    Raises :class:`~petriflow.errors.ExportError` when ``out`` names no file or two nets
    would share one.

    >>> output_paths("net.svg", ["a/b"])
    [PosixPath('net.svg')]
    >>> output_paths("out/net.svg", ["a/b", "c d"])
    [PosixPath('out/net-a_b.svg'), PosixPath('out/net-c_d.svg')]
    """
    path = Path(out)
    if path.name in ("", ".", "..") or str(out).endswith(("/", "\\")):
        raise ExportError(f"{option} {str(out)!r} names a folder, not a file; give a file "
                          f"name such as out.svg")
    if len(names) == 1:
        return [path]
    safe = [_UNSAFE.sub("_", name).strip(".") or "_" for name in names]
    paths = [path.with_name(f"{path.stem}-{name}{path.suffix}") for name in safe]
    if len(set(paths)) != len(paths):
        raise ExportError(f"the nets {', '.join(map(repr, names))} would share output files; "
                          f"rename them")
    return paths
