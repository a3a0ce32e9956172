"""What the outside may change: parameters, the graph's inputs, the graph, activity.

Parameters and fed messages may change while a run goes on (thread-safe: a fed message
reaches the token game through its inbox); a graph change (dissertation section 9.2) and a
reset of activity are made between runs, outside the token game, and start a new segment
of the record.
"""

from __future__ import annotations

from typing import Any

from petriflow.compile import compile_graph
from petriflow.errors import GraphError, RunError
from petriflow.graph import Graph
from petriflow.runtime._change import carry
from petriflow.runtime._handlers import Live
from petriflow.runtime._setup import Setup

__all__ = ["Control"]


class Control(Setup):
    """The public controls of a run (see the module)."""

    def _param_owner(self, node: str, name: str) -> Live:
        live = self._live.get(node)
        if live is None or live.obj is None:
            raise GraphError(f"graph {self.graph.name!r} has no node {node!r}", node=node,
                             rule="unknown-node")
        known = [p.name for p in live.obj.spec.params]
        if name not in known:
            raise GraphError(f"node {node!r} has no parameter {name!r}; its parameters are: "
                             f"{', '.join(known) or 'none'}", node=node, rule="unknown-param")
        return live

    def get_param(self, node: str, name: str) -> Any:
        """The current value of parameter ``name`` of ``node`` (thread-safe)."""
        live = self._param_owner(node, name)
        with self._param_lock:
            return live.obj.params[name]

    def set_param(self, node: str, name: str, value: Any) -> None:
        """Set parameter ``name`` of ``node``; the node's next handler sees it
        (thread-safe).  A value that does not conform to the parameter's declared type is
        refused with a :class:`~petriflow.errors.GraphError` and changes nothing."""
        live = self._param_owner(node, name)
        live.obj.spec.check_param(node, name, value)
        self._set_param(live, name, value)

    def feed(self, port: str, value: Any) -> None:
        """Queue ``value`` for the graph's data input ``port`` (``*O``) or event input
        (``*E``); thread-safe."""
        live = self._live.get("*" + port)
        if live is None or live.plan.port is None or live.plan.port.kind not in ("*O", "*E") \
                or live.plan.port.init:
            inputs = [p.name for p in self.graph.ports.values()
                      if p.kind in ("*O", "*E") and not p.init]
            raise GraphError(f"graph {self.graph.name!r} has no input port {port!r}; its "
                             f"inputs are: {', '.join(inputs) or 'none'}", port=port,
                             rule="unknown-port")
        with self._wake:
            self._inbox.append(("feed", port, value))
            self._wake.notify_all()

    def change(self, graph: Graph) -> None:
        """Go on with ``graph`` (the running graph with nodes and connections added or
        removed, dissertation section 9.2): recompile, and carry the marking over.

        Call it between :meth:`run` calls.  Nodes with the same id and type keep their
        objects, profiles and unfinished handlers; places with the same name keep their
        tokens and messages; new elements start as in the new net's initial marking.  A
        connection added to an output (or event) that has already sent to its siblings and
        waits for their notifications receives ``⊥``, as CS::APEX does (or, when the
        connection can carry no ``⊥``, counts as already notified).  The record starts a new
        segment of the new net from the carried-over marking (:attr:`nets` gives the nets).
        A change the runtime cannot carry over consistently raises ``RunError`` and changes
        nothing.
        """
        if self._running:
            raise RunError("change the graph between runs: stop the run first")
        if self._inflight:
            running = [k for k, live in self._live.items() if live.job is not None
                       and live.job.running] or ["(one waiting for its thread)"]
            raise RunError(f"change the graph when no handler runs: the last run ended with "
                           f"node {running[0]!r} still running; run on until it returns",
                           node=running[0])
        if not isinstance(graph, Graph):
            raise RunError(f"change needs a Graph, got {type(graph).__name__}")
        new = compile_graph(graph, colours=True)
        marks, vals = carry(self.net, self._marks, self._vals, new)
        self._end_segment()
        self._nets.append(self._segment_net)
        self._timers.clear()
        self.graph = graph
        self._install(new, marks, vals, self._live)

    def reset_activity(self) -> None:
        """Make every node inactive without restarting, as CS::APEX's reset does.

        Tokens already on their way keep their modifiers.  The change is made outside the
        token game, so the record starts a new segment from the new marking.
        """
        if self._running and self.scheduler == "threaded":
            raise RunError("reset_activity while a threaded run is going: stop it first")
        self._end_segment()
        for pn in self._plan.nodes.values():
            if pn.activity is not None and self._marks[pn.activity[0]]:
                self._set_tokens(pn.activity[0], 0)
                self._set_tokens(pn.activity[1], 1)
        self._begin_segment(self.net.describe_marking(self._marks), "reset-activity")
