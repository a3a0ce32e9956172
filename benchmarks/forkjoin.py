"""Fork-join pipeline graphs of growing width, the dataflow benchmark family.

``forkjoin_graph(width, depth)`` is the shape a perception pipeline takes when one sensor
frame is handed to ``width`` independent branches (filters, detectors) whose results one
node fuses:

    camera -> fork -> w0_0 -> ... -> w0_{depth-1} -> join -> sink
                   -> w1_0 -> ... -> w1_{depth-1} ->
                   ...

Every node is synchronous, so the compiled net is 1-safe and deadlock-free, and the
branches interleave freely: the reachable state space grows exponentially with the width
(each branch of depth 1 alone contributes a handful of local states), while the stubborn
set reduced search only needs to follow one interleaving.  ``forkjoin(width, depth)`` is
the compiled flow-level net (:func:`petriflow.compile.compile_graph`).

    python benchmarks/forkjoin.py 4       # explore one width and print its size
"""

from __future__ import annotations

import sys
from functools import cache
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from petriflow.compile import compile_graph
from petriflow.graph import Graph, Input, Node, Output, node
from petriflow.nets import Net

__all__ = ["forkjoin", "forkjoin_graph"]


@node
def camera() -> int:
    """Publish one frame."""
    return 0


@node
def stage(x: int) -> int:
    """One step of a branch."""
    return x


@node
def sink(x: int) -> None:
    """Consume the fused result."""


def _process(self: Node, *values: int) -> tuple[int, ...] | int:
    return values


@cache
def _fork(width: int) -> type[Node]:
    ports: dict[str, object] = {f"out{i}": Output(int) for i in range(width)}
    ports.update(x=Input(int), process=_process)
    return type(f"Fork{width}", (Node,), ports)


@cache
def _join(width: int) -> type[Node]:
    ports: dict[str, object] = {f"x{i}": Input(int) for i in range(width)}
    ports.update(out=Output(int), process=_process)
    return type(f"Join{width}", (Node,), ports)


def forkjoin_graph(width: int, depth: int = 1) -> Graph:
    """The fork-join pipeline graph with ``width`` branches of ``depth`` stages each."""
    if width < 1 or depth < 1:
        raise ValueError(f"width={width}, depth={depth}: give a width and a depth >= 1")
    g = Graph(f"forkjoin_{width}x{depth}")
    cam, fork, join = g.add(camera, "camera"), g.add(_fork(width), "fork"), g.add(
        _join(width), "join")
    g.connect(cam.out, fork.x)
    for i in range(width):
        prev = fork[f"out{i}"]
        for j in range(depth):
            s = g.add(stage, f"w{i}_{j}")
            g.connect(prev, s.x)
            prev = s.out
        g.connect(prev, join[f"x{i}"])
    g.connect(join.out, g.add(sink, "sink").x)
    return g


def forkjoin(width: int, depth: int = 1) -> Net:
    """The compiled (flow-level) net of :func:`forkjoin_graph`."""
    return compile_graph(forkjoin_graph(width, depth))


if __name__ == "__main__":
    from petriflow.check import explore

    w = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    d = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    net = forkjoin(w, d)
    space = explore(net, progress=False)
    print(f"{net!r}: {space.states:,} states, {space.edges:,} edges, "
          f"{space.seconds:.2f} s ({space.states / max(space.seconds, 1e-9):,.0f} states/s)")
