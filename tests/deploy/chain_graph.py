"""A small chain for the deployment tests: a counting source, a doubling stage and a sink
that writes what it got to the file named by ``PETRIFLOW_TEST_OUT`` (one line each)."""

from __future__ import annotations

import os

import numpy as np

from petriflow.graph import Graph, Input, Node, Output, node


class Counter(Node):
    """Publish 0, 1, 2, ..."""

    out = Output(int)

    def __init__(self, **params: object) -> None:
        super().__init__(**params)
        self.n = -1

    def process(self) -> int:
        self.n += 1
        return self.n


@node
def double(x: int) -> int:
    """Twice the input."""
    return 2 * x


@node
def as_array(x: int) -> np.ndarray:
    """The input as an array of 160 kB (larger messages go by dora's zero-copy path)."""
    return np.full(20_000, x, dtype=np.float64)


class Sink(Node):
    """Append each value it gets to the output file."""

    x = Input(np.ndarray)

    def process(self, x: np.ndarray) -> None:
        path = os.environ.get("PETRIFLOW_TEST_OUT")
        if path:
            with open(path, "a", encoding="utf-8") as f:
                f.write(f"{float(x[0])!r} {int(np.all(x == x[0]))} {x.size}\n")


graph = Graph("chain")
source = graph.add(Counter, "source")
stage = graph.add(double, "double")
arr = graph.add(as_array, "as_array")
sink = graph.add(Sink, "sink")
graph.connect(source.out, stage.x)
graph.connect(stage.out, arr.x)
graph.connect(arr.out, sink.x)
