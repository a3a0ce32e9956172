"""The reference runtime: runs a graph by playing the token game of its compiled net.

:class:`Runtime` compiles a graph at the colour level and fires only what the net enables;
node code runs between ``ti`` and ``to`` (``process``) and between ``fire`` and ``done``
(slots).  Runs are recorded as firing sequences, and :func:`replay` checks a record against
the net with :func:`petriflow.nets.fire` alone.

What node code may call on ``self`` while a handler runs (the typed API of
:class:`petriflow.graph.Node`, answered through the context the runtime installs):
``self.trigger("event", value)`` and ``self.publish("output", value)``;
``self.is_active()`` tells the node's activity (AFG); ``self.params`` holds the parameters
(settable while running with :meth:`Runtime.set_param`), ``self.clock`` is the runtime's
clock and ``self.node_id`` the node's id.  A handler returns its outputs: the message of
its one output, a tuple or a dict (of some of them; the others get ``⊥``) for several,
``None`` for ``⊥`` (no message).

The runtime enforces the node's contract on every run of a handler: a return value of the
wrong shape or naming an output the node does not have, a message of the wrong type, an
event the handler may not trigger, an ``always`` event not triggered (or triggered twice),
or two members of an exclusive group in one run raise
:class:`~petriflow.errors.ContractError` (node code that catches it has still broken its
contract).  Each failure, a breach or an exception of node code
(:class:`~petriflow.errors.NodeError`), is recorded as an :class:`Incident` and handled by
the runtime's ``on_error`` policy: ``"stop"`` the run, or ``"disable"`` the node.

>>> from petriflow.graph import Graph, node
>>> @node
... def tick() -> int:
...     return 7
>>> @node
... def sink(x: int) -> None: ...
>>> g = Graph("mini")
>>> a, b = g.add(tick, "a"), g.add(sink, "b")
>>> c = g.connect(a.out, b.x)
>>> rt = Runtime(g)
>>> tap = rt.tap(c.id)
>>> rt.run(steps=40).steps
40
>>> tap.messages[0].message
7
>>> replay(rt.net, rt.record) == rt.marking
True
"""

from petriflow.runtime._clock import Clock, RealClock, SimClock
from petriflow.runtime._record import Record, Segment, load_record, replay, save_record
from petriflow.runtime._report import (
    ConnectionState,
    HandlerProfile,
    Incident,
    NodeProfile,
    NodeState,
    RunReport,
    Snapshot,
    Tap,
    TapMessage,
)
from petriflow.runtime._runtime import Runtime
from petriflow.runtime._stream import RecordFile, RecordWriter, SegmentHead, open_record

__all__ = [
    "Clock",
    "ConnectionState",
    "HandlerProfile",
    "Incident",
    "NodeProfile",
    "NodeState",
    "RealClock",
    "Record",
    "RecordFile",
    "RecordWriter",
    "RunReport",
    "Runtime",
    "Segment",
    "SegmentHead",
    "SimClock",
    "Snapshot",
    "Tap",
    "TapMessage",
    "load_record",
    "open_record",
    "replay",
    "save_record",
]
