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
clock and ``self.node_id`` the node's id.  The runtime enforces the node's contract: an
``always`` event not triggered (or triggered twice) in a run, or two members of an
exclusive group in one run, raise :class:`~petriflow.errors.ContractError`.  A handler
returns its outputs: the message of its one output, a tuple or dict for several, ``None``
for ``⊥`` (no message).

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
    Incident,
    NodeProfile,
    NodeState,
    RunReport,
    Snapshot,
    Tap,
    TapMessage,
)
from petriflow.runtime._runtime import Runtime

__all__ = [
    "Clock",
    "ConnectionState",
    "Incident",
    "NodeProfile",
    "NodeState",
    "RealClock",
    "Record",
    "RunReport",
    "Runtime",
    "Segment",
    "SimClock",
    "Snapshot",
    "Tap",
    "TapMessage",
    "load_record",
    "replay",
    "save_record",
]
