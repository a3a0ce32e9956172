"""What the run looks like from outside: marking, nodes, profiles, taps and snapshots.

Read between runs, or (``incidents``, a tap's callback) while one goes on; none of these
changes the run, except that a tap gives its connection's transitions a hook, so they no
longer fire fused (the choices and the record stay the same).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from functools import partial
from typing import Any, Literal

from petriflow.errors import GraphError
from petriflow.nets import Marking
from petriflow.runtime._firing import Firing
from petriflow.runtime._plan import BOTTOM
from petriflow.runtime._report import (
    ConnectionState,
    Incident,
    NodeProfile,
    NodeState,
    Snapshot,
    Tap,
    TapMessage,
)

__all__ = ["Observing"]


class Observing(Firing):
    """The public queries of a run (see the module)."""

    def received(self, port: str) -> list[Any]:
        """The messages the graph sent out of its output or event port ``port``, in order,
        that :meth:`take` has not taken (all of them, if it never has)."""
        return list(self._outgoing(port))

    def take(self, port: str) -> list[Any]:
        """The messages the graph sent out of ``port`` since the last :meth:`take`, which
        the runtime then forgets: what a program running for hours calls, since
        :meth:`received` keeps every message until taken.  Thread-safe: a message that
        leaves the graph while it runs is in this call's answer or in the next one's."""
        queue = self._outgoing(port)
        taken = []
        while queue:
            taken.append(queue.popleft())
        return taken

    def _outgoing(self, port: str) -> deque[Any]:
        """The messages waiting at the graph's output or event port ``port``."""
        queue = self._received.get(port)
        if queue is None:
            ports = self.graph.ports
            if port not in ports or ports[port].kind not in ("*I", "*S"):
                outputs = [p.name for p in ports.values() if p.kind in ("*I", "*S")]
                raise GraphError(f"graph {self.graph.name!r} has no output port {port!r}; "
                                 f"its outputs are: {', '.join(outputs) or 'none'}",
                                 port=port, rule="unknown-port")
            queue = self._received.setdefault(port, deque())
        return queue

    @property
    def marking(self) -> Marking:
        """The current marking of :attr:`net`."""
        return Marking(self._marks)

    @property
    def steps(self) -> int:
        """How many transitions fired so far."""
        return self._steps

    @property
    def incidents(self) -> tuple[Incident, ...]:
        """The node failures so far, in order."""
        return tuple(self._incidents)

    def node(self, node_id: str) -> Any:
        """The node object the runtime created for ``node_id``."""
        live = self._live.get(node_id)
        if live is None or live.obj is None:
            raise GraphError(f"graph {self.graph.name!r} has no node {node_id!r}; its nodes "
                             f"are: {', '.join(k for k, v in self._live.items() if v.obj)}",
                             node=node_id, rule="unknown-node")
        return live.obj

    def active_nodes(self) -> frozenset[str]:
        """The nodes whose ``k/active`` place is marked (AFG; empty otherwise)."""
        return frozenset(k for k, pn in self._plan.nodes.items()
                         if pn.activity is not None and self._marks[pn.activity[0]])

    def profile(self) -> dict[str, NodeProfile]:
        """Per node: how often its code ran and for how long."""
        return {k: NodeProfile(k, v.count, v.total, v.longest, v.errors,
                               {h: t.profile(h) for h, t in v.tallies.items()})
                for k, v in self._live.items() if v.obj is not None}

    def tap(self, connection: str, *, maxlen: int | None = 1000,
            callback: Callable[[TapMessage], None] | None = None) -> Tap:
        """Watch the tokens entering ``connection`` (its id, ``src.port->dst.port``)."""
        if connection not in self._plan.connections:
            raise GraphError(f"graph {self.graph.name!r} has no connection {connection!r}; "
                             f"its connections are: {', '.join(self._plan.connections)}",
                             rule="unknown-connection")
        tap = Tap(connection, maxlen, callback)
        taps = self._taps.setdefault(connection, [])
        taps.append(tap)
        for t, _ in self._plan.conn_inputs.get(connection, ()):
            self._hooks[t] = partial(self._tapped, taps)
        self._fuse_steps()
        return tap

    def _tapped(self, taps: list[Tap], t: int) -> None:
        net = self.net
        p = self._post[t][0]
        message = TapMessage(self._steps, self.clock.now(), net.places[p].colour or "",
                             None if net.places[p].colour == BOTTOM else self._vals[p])
        for tap in taps:
            tap._see(message)

    @property
    def next_timer(self) -> float | None:
        """When, on the runtime's clock, the next rated node is due (``None``: none is)."""
        return self._timers[0][0] if self._timers else None

    def snapshot(self) -> Snapshot:
        """The marking in graph terms: each node's state and each connection's token."""
        marks, net = self._marks, self.net
        nodes = {}
        for k, pn in self._plan.nodes.items():
            if pn.kind != "node":
                continue
            live = self._live[k]
            active = None if pn.activity is None else bool(marks[pn.activity[0]])
            if live.disabled:
                state: Literal["idle", "running", "waiting", "disabled"] = "disabled"
            elif live.job is not None:
                state = "running"
            elif any(marks[net.place_index[n]] for n in (f"{k}/sent", f"{k}/notify")
                     if n in net.place_index):
                state = "waiting"
            else:
                state = "idle"
            handler = None if live.job is None else live.job.handler
            nodes[k] = NodeState(state, handler, active)
        conns: dict[str, ConnectionState] = {c: ConnectionState("empty", None, None)
                                             for c in self._plan.connections}
        for i, p in enumerate(net.places):
            if not marks[i] or p.element not in conns:
                continue
            if p.role in ("in", "buf", "out"):
                message = None if p.colour == BOTTOM else self._vals[i]
                conns[p.element] = ConnectionState(p.role, p.colour, message)  # type: ignore[arg-type]
            elif p.role in ("nin", "nback") and conns[p.element].stage == "empty":
                conns[p.element] = ConnectionState("notifying", None, None)
        return Snapshot(self._steps, self.clock.now(), nodes, conns,
                        net.describe_marking(marks))
