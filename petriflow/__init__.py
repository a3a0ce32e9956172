"""petriflow: robot dataflow graphs with a formal meaning.

Graphs (SDF+, hybrid flow graphs, activity flow graphs) compile to explicit Petri nets; the
model checker proves what those nets do; the reference runtime executes the same nets.

The names below are imported when first used, so that ``import petriflow.nets`` or the
``petriflow`` command does not pay for the compiler and the runtime it does not need
(nor ``__version__`` for the package metadata, which takes tens of milliseconds to read).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    __version__: str

    from petriflow.compile import compile_graph
    from petriflow.graph import (
        Event,
        Graph,
        Input,
        Node,
        Output,
        Param,
        Slot,
        graph_factory,
        node,
    )
    from petriflow.runtime import Runtime, replay

__all__ = [
    "Event",
    "Graph",
    "Input",
    "Node",
    "Output",
    "Param",
    "Runtime",
    "Slot",
    "__version__",
    "compile_graph",
    "graph_factory",
    "node",
    "replay",
]

#: Where each lazily imported public name lives.
_HOMES = {
    "compile_graph": "petriflow.compile",
    **dict.fromkeys(("Event", "Graph", "Input", "Node", "Output", "Param", "Slot",
                     "graph_factory", "node"), "petriflow.graph"),
    "Runtime": "petriflow.runtime",
    "replay": "petriflow.runtime",
}


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("petriflow")
    except PackageNotFoundError:  # running from a source tree that was never installed
        return "0.0.0+unknown"


def __getattr__(name: str) -> object:
    if name == "__version__":
        value: object = _version()
        globals()[name] = value
        return value
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'petriflow' has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
