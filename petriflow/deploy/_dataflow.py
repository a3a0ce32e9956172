"""The dora dataflow of a partition: one dora node per part.

Each link (one connection, one direction) is a dora output of its source part and an
input of its target part with ``queue_size: 1`` and ``queue_policy: backpressure``: the net
puts at most one token on a link at a time (its buffer, or its notification, is 1-safe),
so the queue is never full when a token is sent, and dora never drops one.  Every part
also has a control output ``ctl`` that every other part takes (its end, and beats).
Restarts are off (``restart_policy: never``): a restarted part would begin the token game
again from the initial marking while the others are elsewhere in it.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

from petriflow.deploy._mission import check_clock
from petriflow.deploy._partition import Partition

__all__ = ["dataflow_yaml"]

#: beats and an end: room enough that a part busy in a handler never blocks a beat
_CTL_QUEUE = 64


def _q(text: str) -> str:
    """A YAML double-quoted scalar (JSON's escapes are YAML's)."""
    return json.dumps(text, ensure_ascii=False)


def dataflow_yaml(split: Partition, graph_file: str | Path, *, graph: str | None = None,
                  parts: Mapping[str, Sequence[str]], base: str | Path = ".",
                  python: str | None = None, records: str | Path | None = "records",
                  duration: float | None = None, steps: int | None = None,
                  answer_timeout: float = 10.0, env: Mapping[str, str] | None = None,
                  sim_clock: bool = False) -> str:
    """The dora dataflow (YAML text) that runs ``split``; paths are written relative to
    ``base``, the folder of the dataflow file (dora runs each node there); ``env`` adds
    environment variables to every part (``PYTHONPATH`` for a checkout, say);
    ``sim_clock`` runs the part on a simulated clock, which only one part may do
    (:func:`~petriflow.deploy._mission.check_clock` raises the
    :class:`~petriflow.errors.DeployError` otherwise).

    >>> from petriflow.graph import Graph, node
    >>> from petriflow.deploy import partition
    >>> @node
    ... def a() -> int:
    ...     return 1
    >>> @node
    ... def b(x: int) -> None: ...
    >>> g = Graph("g"); _ = g.connect(g.add(a, "a").out, g.add(b, "b").x)
    >>> text = dataflow_yaml(partition(g, {"p": ["a"], "q": ["b"]}), "g.py",
    ...                      parts={"p": ["a"], "q": ["b"]}, python="python3")
    >>> "queue_policy: backpressure" in text and "restart_policy: never" in text
    True
    """
    def rel(path: str | Path) -> str:
        return os.path.relpath(Path(path).resolve(), Path(base).resolve())

    check_clock(split, sim_clock)
    exe = python or sys.executable
    lines = [f"# petriflow deployment of graph {split.net.name!r} from {rel(graph_file)}: "
             f"{len(split.parts)} parts, {len(split.links)} links",
             "# run: dora run THIS_FILE (or dora start THIS_FILE on a cluster)",
             "nodes:"]
    for part, members in split.parts.items():
        args = ["-m", "petriflow.deploy", rel(graph_file), "--part", part,
                "--answer-timeout", f"{answer_timeout:g}"]
        if graph is not None:
            args += ["--graph", graph]
        if records is not None:
            args += ["--record", str(Path(rel(records)) / f"{part}.json")]
        if duration is not None:
            args += ["--duration", f"{duration:g}"]
        if steps is not None:
            args += ["--steps", str(steps)]
        if sim_clock:
            args.append("--sim-clock")
        lines += [f"  - id: {part}",
                  f"    # nodes: {', '.join(members)}",
                  f"    path: {_q(exe)}",
                  f"    args: {_q(' '.join(args))}",
                  "    restart_policy: never",
                  "    env:",
                  f"      PETRIFLOW_PARTS: {_q(json.dumps(dict(parts)))}",
                  *(f"      {k}: {_q(v)}" for k, v in (env or {}).items()),
                  "    outputs:"]
        lines += [f"      - {k.id}" for k in split.links_from(part)]
        lines += ["      - ctl", "    inputs:"]
        for k in split.links_into(part):
            lines += [f"      # {k.direction} of {k.connection}",
                      f"      {k.id}: {{source: {k.source}/{k.id}, queue_size: 1, "
                      f"queue_policy: backpressure}}"]
        for other in split.parts:
            if other != part:
                lines.append(f"      ctl_{other}: {{source: {other}/ctl, queue_size: "
                             f"{_CTL_QUEUE}, queue_policy: backpressure}}")
    return "\n".join(lines) + "\n"
