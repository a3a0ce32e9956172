"""Generic nodes: the building blocks every graph of the dissertation reuses.

Each type declares its contract (SEMANTICS.md section 7) so that the checker can prove a
graph built from them without running them: which outputs may be ``⊥``, which handlers
trigger which events, the activity rule.  The references are to the dissertation in
``seed/``: switch (3.6.1), filter and throttle (3.6.2), buffer and emitter (3.6.3),
parameter optimisation (3.6.4, 9.3.1), converging streams (5.4.2), static value, ``streq``
and the activity gate (8.1.1, figure 8.1), the map lookup (figure 8.2) and the delay
(figure 8.10).

Sources run as fast as they are notified unless they have a rate: give rated sources
(``Runtime(..., rates={id: hz})`` or the class attribute ``rate``) when the runtime runs on
a :class:`~petriflow.runtime.SimClock`, since simulated time moves only when nothing else
can happen.
"""

from __future__ import annotations

import math
import queue
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from petriflow.errors import GraphError
from petriflow.graph import Event, Input, Node, Output, Param, slot

__all__ = [
    "ActivityGate",
    "ActivitySwitch",
    "Buffer",
    "Converge",
    "Delay",
    "Emitter",
    "Evaluate",
    "Filter",
    "Join",
    "MapLookup",
    "Optimizer",
    "StaticValue",
    "StringCompare",
    "Switch",
    "Throttle",
    "first_of",
]


def _param_error(node: Node, name: str, message: str) -> GraphError:
    return GraphError(f"node type {node.spec.name!r}: parameter {name!r} {message}",
                      node=node.spec.name, port=name, rule="param")


class StaticValue(Node):
    """A source that publishes its parameter ``value`` every time it runs (figure 8.1).

    Examples
    --------
    >>> StaticValue(value="start").process()
    'start'
    """

    value = Param("")
    out = Output(Any)

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        if self.params["value"] is None:
            raise _param_error(self, "value", "is None, which would be ⊥; its output "
                               "always emits a message, so give a value")

    def process(self) -> Any:
        """The parameter ``value``."""
        return self.params["value"]


class Buffer(Node):
    """A synchronous source fed by a slot (section 3.6.3, figure 3.22a).

    ``set`` stores the message it receives.  While ``latch`` is true the buffer publishes
    the latest message on every run; otherwise it publishes each message once and ``⊥``
    until a new one arrives.  Before the first message it publishes ``⊥``.

    Examples
    --------
    >>> b = Buffer(latch=False)
    >>> b.set(3); b.process(), b.process()
    (3, None)
    """

    latch = Param(True)
    out = Output(Any, emits="maybe")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self._value: Any = None
        self._fresh = False

    @slot
    def set(self, value: Any) -> None:
        """Store ``value`` as the message to publish."""
        self._value, self._fresh = value, True

    def process(self) -> Any:
        """The stored message (``None``, ``⊥``, when there is none to publish)."""
        fresh, self._fresh = self._fresh, False
        return self._value if fresh or self.params["latch"] else None


class Emitter(Node):
    """Turns data flow into events (section 3.6.3, figure 3.22b).

    Every message on ``value`` for which ``condition(value)`` holds (every message when
    ``condition`` is ``None``) triggers ``emitted`` with the message.

    Examples
    --------
    >>> Emitter.spec.events
    (Event(Any, triggered_by=('process',)),)
    """

    condition = Param(None)
    value = Input(Any)
    emitted = Event(Any, triggered_by="process")

    def process(self, value: Any) -> None:
        """Trigger ``emitted`` when the condition holds."""
        condition: Callable[[Any], bool] | None = self.params["condition"]
        if condition is None or condition(value):
            self.trigger("emitted", value)


class Switch(Node):
    """Conditional branching (section 3.6.1, figure 3.20).

    ``value`` goes to ``if_true`` when ``condition`` is true, else to ``if_false``; the
    other output gets ``⊥``.

    Examples
    --------
    >>> Switch().process(5, False)
    (None, 5)
    """

    value = Input(Any)
    condition = Input(bool)
    if_true = Output(Any, emits="maybe")
    if_false = Output(Any, emits="maybe")

    def process(self, value: Any, condition: bool) -> tuple[Any, Any]:
        """``(value, ⊥)`` or ``(⊥, value)``."""
        return (value, None) if condition else (None, value)


class Filter(Node):
    """Forwards a message when ``predicate(message)`` holds, else ``⊥`` (section 3.6.2).

    Examples
    --------
    >>> f = Filter(predicate=lambda x: x > 2)
    >>> f.process(1), f.process(3)
    (None, 3)
    """

    predicate = Param(None)
    value = Input(Any)
    out = Output(Any, emits="maybe")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        if not callable(self.params["predicate"]):
            raise _param_error(self, "predicate", f"must be a function message -> bool, got "
                               f"{self.params['predicate']!r}")

    def process(self, value: Any) -> Any:
        """``value`` or ``⊥``."""
        return value if self.params["predicate"](value) else None


class Throttle(Node):
    """Forwards every ``n``-th message and ``⊥`` for the ``n - 1`` between (section 3.6.2).

    Examples
    --------
    >>> t = Throttle(n=3)
    >>> [t.process(i) for i in range(6)]
    [0, None, None, 3, None, None]
    """

    n = Param(2)
    value = Input(Any)
    out = Output(Any, emits="maybe")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        n = self.params["n"]
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise _param_error(self, "n", f"must be an int >= 1, got {n!r}")
        self._seen = 0

    def process(self, value: Any) -> Any:
        """``value`` on every ``n``-th call, ``⊥`` otherwise."""
        n = self.params["n"]
        keep = self._seen % n == 0
        self._seen += 1
        return value if keep else None


class ActivityGate(Node):
    """Forwards its message only while active, else ``⊥`` (section 8.1.1, figure 8.1b).

    On an active outgoing connection the forwarded message carries the activity on, so a
    gate hands activity on with exactly one message.  The runtime emits the ``⊥`` of an
    inactive gate; ``process`` just forwards.

    Examples
    --------
    >>> ActivityGate.spec.activity
    'gate'
    """

    activity = "gate"
    value = Input(Any)
    out = Output(Any)

    def process(self, value: Any) -> Any:
        """``value`` (the runtime turns it into ``⊥`` while the gate is inactive)."""
        return value


class ActivitySwitch(Switch):
    """A switch that routes activity: while active, ``value`` goes to ``if_true`` or
    ``if_false`` as ``condition`` says; while inactive both outputs are ``⊥``.

    With both outputs on active connections the message hands the activity to exactly one
    branch (the AFG form of figure 3.20).

    Examples
    --------
    >>> ActivitySwitch.spec.activity, ActivitySwitch().process(1, True)
    ('gate', (1, None))
    """

    # Switch's ports and routing; the gate contract adds "only while active".
    activity = "gate"


class StringCompare(Node):
    """``streq`` (figure 8.1a): ``equal`` tells whether ``a == b``; ``matched`` fires when
    they are equal.

    Examples
    --------
    >>> StringCompare.spec.describe_ports()
    'its inputs are: a, b; its outputs are: equal; its events are: matched'
    """

    a = Input(str)
    b = Input(str)
    equal = Output(bool)
    matched = Event(str, triggered_by="process")

    def process(self, a: str, b: str) -> bool:
        """Whether ``a == b`` (and trigger ``matched`` when so)."""
        if a == b:
            self.trigger("matched", a)
        return a == b


class MapLookup(Node):
    """Looks ``key`` up in ``map`` (figure 8.2): the value, or ``⊥`` and the event
    ``missing`` when the key is absent or maps to ``None``.

    ``map`` is a mapping or a function key -> value (``None`` for unknown keys).

    Examples
    --------
    >>> MapLookup.spec.events
    (Event(Any, triggered_by=('process',)),)
    """

    key = Input(Any)
    map = Input(Any)
    value = Output(Any, emits="maybe")
    missing = Event(Any, triggered_by="process")

    def process(self, key: Any, map: Mapping[Any, Any] | Callable[[Any], Any]) -> Any:
        """``map[key]``, or ``⊥`` after triggering ``missing`` with the key."""
        found = map.get(key) if isinstance(map, Mapping) else map(key)
        if found is None:
            self.trigger("missing", key)
        return found


class Delay(Node):
    """Triggers ``elapsed`` ``seconds`` after a message reached ``start`` (figure 8.10).

    As in figure 8.10b the delay takes the stream that starts it (the planner's path) as
    a synchronous input: every message restarts it, and every run, ``⊥`` included (the
    input is optional), looks at the runtime's clock (``self.clock``).  So the delay is
    exact to the stream's period and adds no source and no asynchronous path of its own
    to the graph.  It triggers ``elapsed`` once per start, with the start's message.

    Examples
    --------
    >>> Delay.spec.describe_ports()
    'its inputs are: start, in_seconds; its outputs are: out_seconds; its events are: elapsed'
    """

    seconds = Param(1.0)
    start = Input(Any, optional=True)
    elapsed = Event(Any, triggered_by="process")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        s = self.params["seconds"]
        if not isinstance(s, int | float) or isinstance(s, bool) or not s >= 0:
            raise _param_error(self, "seconds", f"must be a number >= 0, got {s!r}")
        self._due: float | None = None
        self._message: Any = None

    def process(self, start: Any = None) -> None:
        """Restart on a message; trigger ``elapsed`` once the delay is over."""
        now = self.clock.now()
        if start is not None:
            self._due, self._message = now + self.params["seconds"], start
        elif self._due is not None and now >= self._due:
            self._due = None
            self.trigger("elapsed", self._message)


class Join(Node):
    """Joins two synchronous streams into one ``(a, b)`` message; ``b`` is optional.

    Examples
    --------
    >>> Join().process(1, 2)
    (1, 2)
    """

    a = Input(Any)
    b = Input(Any, optional=True)
    out = Output(tuple)

    def process(self, a: Any, b: Any = None) -> tuple[Any, Any]:
        """``(a, b)``."""
        return (a, b)


class Converge(Node):
    """Converging data streams (section 5.4.2, figure 5.8b): ``inp`` takes any number of
    streams (output -> slot connections, each at its own rate) and re-emits every message
    it receives as the event ``out``.

    Examples
    --------
    >>> Converge.spec.slots, Converge.spec.events
    ((Slot(Any, handler='inp'),), (Event(Any, triggered_by=('inp',)),))
    """

    out = Event(Any, triggered_by="inp")

    @slot
    def inp(self, message: Any) -> None:
        """Re-emit ``message``."""
        self.trigger("out", message)


class Optimizer(Node):
    """A parameter optimiser for a graph (sections 3.6.4 and 9.3.1, figure 3.23).

    Each run publishes the next parameter vector ``candidate`` that
    :func:`scipy.optimize.differential_evolution` asks to evaluate; the fitness comes back
    on the slot ``fitness`` (lower is better), typically from an :class:`Evaluate` node by
    an output -> slot connection.  The optimiser runs on a worker thread whose objective
    waits for the graph's answer, so the graph drives it step by step.  When it has
    finished it triggers ``finished`` with the ``OptimizeResult`` and publishes ``⊥``.

    Parameters (``bounds``: one ``(low, high)`` per parameter; ``maxiter``, ``popsize``,
    ``seed``: those of ``differential_evolution``, which runs with ``polish=False``).

    Examples
    --------
    >>> opt = Optimizer(bounds=[(-1.0, 1.0)], maxiter=2, popsize=3)
    >>> opt.trigger = lambda event, result: print(event, result.nfev > 0)
    >>> while (x := opt.process()) is not None:
    ...     opt.fitness(float(x[0] ** 2))
    finished True
    """

    bounds = Param(((0.0, 1.0),))
    maxiter = Param(20)
    popsize = Param(8)
    seed = Param(0)
    candidate = Output(np.ndarray, emits="maybe")
    finished = Event(Any, triggered_by="process")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        bounds = self.params["bounds"]
        if not (isinstance(bounds, Sequence) and bounds and all(
                isinstance(b, Sequence) and len(b) == 2 and b[0] < b[1] for b in bounds)):
            raise _param_error(self, "bounds", f"must be a sequence of (low, high) pairs with "
                               f"low < high, got {bounds!r}")
        self._asks: queue.Queue[tuple[str, Any]] = queue.Queue()
        self._tells: queue.Queue[float] = queue.Queue()
        self._thread: threading.Thread | None = None
        self._waiting = False
        self._done = False
        self.result: Any = None

    def _objective(self, x: np.ndarray) -> float:
        self._asks.put(("ask", np.array(x)))
        return self._tells.get()

    def _optimise(self) -> None:
        # imported here: scipy.optimize takes most of a second to import, and only an
        # optimiser needs it
        from scipy.optimize import differential_evolution

        p = self.params
        try:
            result = differential_evolution(
                self._objective, [tuple(b) for b in p["bounds"]], maxiter=p["maxiter"],
                popsize=p["popsize"], rng=p["seed"], polish=False, updating="immediate")
        except BaseException as error:  # handed to the node's thread, which raises it
            self._asks.put(("error", error))
        else:
            self._asks.put(("done", result))

    def process(self) -> np.ndarray | None:
        """The next parameter vector to evaluate, or ``⊥`` once finished."""
        if self._done:
            return None
        if self._waiting:
            raise GraphError(f"node type {self.spec.name!r}: no fitness came back for the "
                             f"last parameters; connect an evaluation to the slot 'fitness'",
                             node=self.spec.name, port="fitness", rule="optimizer-loop")
        if self._thread is None:
            self._thread = threading.Thread(target=self._optimise, daemon=True,
                                            name="petriflow-optimizer")
            self._thread.start()
        kind, payload = self._asks.get()
        if kind == "ask":
            self._waiting = True
            return payload  # type: ignore[no-any-return]
        self._done = True
        if kind == "error":
            raise payload
        self.result = payload
        self.trigger("finished", payload)
        return None

    @slot
    def fitness(self, value: float) -> None:
        """The fitness of the last published parameters."""
        if not self._waiting:
            return
        self._waiting = False
        value = float(value)
        self._tells.put(value if math.isfinite(value) else math.inf)


class Evaluate(Node):
    """The evaluation node of figure 3.23: ``fitness = function(value)``.

    ``function`` is the problem-specific part, a function message -> float.

    Examples
    --------
    >>> Evaluate(function=len).process("abc")
    3.0
    """

    function = Param(None)
    value = Input(Any)
    fitness = Output(float)

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        if not callable(self.params["function"]):
            raise _param_error(self, "function", f"must be a function message -> float, got "
                               f"{self.params['function']!r}")

    def process(self, value: Any) -> float:
        """The fitness of ``value``."""
        return float(self.params["function"](value))


def first_of(n: int) -> type[Node]:
    """A node type with ``n`` optional inputs ``in0`` .. that forwards the first message
    among them (``⊥`` when all are ``⊥``): where controllers of which at most one is in
    charge meet before one actuator.

    It is a synchronous merge: unlike output -> slot connections into one slot it adds no
    asynchronous path to the graph.

    Examples
    --------
    >>> Pick = first_of(3)
    >>> Pick.__name__, Pick().process(None, 2, 3)
    ('FirstOf3', 2)
    """
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise GraphError(f"first_of(n): n must be an int >= 1, got {n!r}", rule="param")

    def process(self: Node, *values: Any) -> Any:
        return next((v for v in values if v is not None), None)

    ns: dict[str, Any] = {f"in{i}": Input(Any, optional=True) for i in range(n)}
    ns.update(out=Output(Any, emits="maybe"), process=process, __module__=__name__,
              __doc__=f"Forwards the first message of its {n} inputs.")
    return type(f"FirstOf{n}", (Node,), ns)
