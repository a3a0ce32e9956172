"""Node types that many test modules use: import them rather than writing them again."""

from __future__ import annotations

from typing import Any

from petriflow.graph import Input, Node, Output, node

__all__ = ["Collect", "Counter", "sink", "src"]


class Counter(Node):
    """A source sending 1, 2, 3, ..."""

    out = Output(int)

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.n = 0

    def process(self) -> int:
        self.n += 1
        return self.n


class Collect(Node):
    """A sink keeping every message it takes, in :attr:`seen`."""

    x = Input(object)

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.seen: list[Any] = []

    def process(self, x: Any) -> None:
        self.seen.append(x)


@node
def src() -> int:
    """A source node type with one ``int`` output, for graphs that are only compiled."""


@node
def sink(x: int) -> None:
    """A sink node type with one ``int`` input, for graphs that are only compiled."""
