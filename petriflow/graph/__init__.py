"""Dataflow graphs: ports, node types and contracts, graphs, sub-graphs, FSMs, validation.

A node type declares its ports once (a :class:`Node` subclass, or a function decorated with
:func:`node`); a :class:`Graph` places nodes and connects their ports, refusing every
mistake when it is made (SEMANTICS.md section 5).  The model reads declarations only;
node code runs in :mod:`petriflow.runtime`.

>>> from petriflow.graph import Graph, Input, Node, Output
>>> class Camera(Node):
...     image = Output(bytes)
...     def process(self): ...
>>> g = Graph("vision")
>>> cam = g.add(Camera, "cam")
>>> cam.image
cam.image
"""

from petriflow.graph._fsm import FSM, FsmTransition
from petriflow.graph._graph import (
    Connection,
    Graph,
    GraphPort,
    NodeHandle,
    NodeInstance,
    PortRef,
    find_sync_cycle,
)
from petriflow.graph._load import GraphFile, graph_factory, load_graph_file, load_graphs
from petriflow.graph._node import Node, NodeContext, NodeSpec, node
from petriflow.graph._ports import Event, Input, Output, Param, Port, Slot, slot
from petriflow.graph._types import conforms, is_compatible, type_name

__all__ = [
    "FSM",
    "Connection",
    "Event",
    "FsmTransition",
    "Graph",
    "GraphFile",
    "GraphPort",
    "Input",
    "Node",
    "NodeContext",
    "NodeHandle",
    "NodeInstance",
    "NodeSpec",
    "Output",
    "Param",
    "Port",
    "PortRef",
    "Slot",
    "conforms",
    "find_sync_cycle",
    "graph_factory",
    "is_compatible",
    "load_graph_file",
    "load_graphs",
    "node",
    "slot",
    "type_name",
]
