"""petriflow: robot dataflow graphs with a formal meaning.

Graphs (SDF+, hybrid flow graphs, activity flow graphs) compile to explicit Petri nets; the
model checker proves what those nets do; the reference runtime executes the same nets.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("petriflow")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

from petriflow.compile import compile_graph
from petriflow.graph import Event, Graph, Input, Node, Output, Slot, graph_factory, node
from petriflow.runtime import Runtime, replay

__all__ = [
    "Event",
    "Graph",
    "Input",
    "Node",
    "Output",
    "Runtime",
    "Slot",
    "__version__",
    "compile_graph",
    "graph_factory",
    "node",
    "replay",
]
