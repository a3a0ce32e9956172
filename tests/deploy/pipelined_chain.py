"""The deployment tests' chain (``chain_graph.py``) with every connection pipelined
(SEMANTICS.md section 11): stage ``i + 1`` takes message ``n`` while stage ``i`` works on
``n + 1``."""

from __future__ import annotations

from petriflow.graph import Graph
from tests.deploy.chain_graph import Counter, Sink, as_array, double

graph = Graph("chain_pipelined", pipelined=True)
source = graph.add(Counter, "source")
stage = graph.add(double, "double")
arr = graph.add(as_array, "as_array")
sink = graph.add(Sink, "sink")
graph.connect(source.out, stage.x)
graph.connect(stage.out, arr.x)
graph.connect(arr.out, sink.x)
