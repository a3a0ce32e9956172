"""Node types: a class with port declarations, or a decorated function.

The graph model reads only the declarations, collected once into a frozen
:class:`NodeSpec` when the class is created; node code (``process``, slot handlers) is the
runtime's business and is never called here.
"""

from __future__ import annotations

import inspect
import typing
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import Any, ClassVar, Literal, Protocol

from petriflow.errors import GraphError, RunError
from petriflow.graph._ports import Emits, Event, Input, Output, Param, Port, Slot
from petriflow.graph._types import conforms, type_name

__all__ = ["Node", "NodeContext", "NodeSpec", "node"]

Activity = Literal["agnostic", "gate", "state"]
_ACTIVITY = ("agnostic", "gate", "state")
_KINDS = ("inputs", "outputs", "slots", "events")


@dataclass(frozen=True, slots=True)
class NodeSpec:
    """Everything the model knows of a node type: its ports, parameters and contract.

    ``has_process`` says whether the type has a processing function (``process``); a type
    without one has only slots and events.  ``essential`` nodes must see ``⊥`` (they process
    it); ``activity`` is ``"agnostic"``, ``"gate"`` (forwards messages only while active)
    or ``"state"`` (triggers its events only while active).  ``forwards_activity`` nodes
    give what ``process`` emits on active connections the modifier the run received
    (SEMANTICS.md section 6, interpretation 1) instead of +1 when active.
    """

    name: str
    inputs: tuple[Input, ...] = ()
    outputs: tuple[Output, ...] = ()
    slots: tuple[Slot, ...] = ()
    events: tuple[Event, ...] = ()
    params: tuple[Param, ...] = ()
    has_process: bool = True
    essential: bool = False
    activity: Activity = "agnostic"
    forwards_activity: bool = False

    def ports(self) -> Iterator[Port]:
        """Every port: inputs, outputs, slots, then events."""
        yield from self.inputs
        yield from self.outputs
        yield from self.slots
        yield from self.events

    def port(self, name: str) -> Port | None:
        """The port called ``name``, or ``None``."""
        return next((p for p in self.ports() if p.name == name), None)

    def handlers(self) -> tuple[str, ...]:
        """The handlers that may trigger events: ``process`` (if any) and every slot."""
        return (("process",) if self.has_process else ()) + tuple(s.name for s in self.slots)

    def triggers(self, event: Event) -> tuple[str, ...]:
        """The handlers that may trigger ``event`` (its contract; default: all)."""
        if event.triggered_by is None:
            return self.handlers()
        if isinstance(event.triggered_by, str):  # Event stores a 1-tuple; a built one may not
            return (event.triggered_by,)
        return event.triggered_by

    def groups(self) -> dict[str, tuple[Event, ...]]:
        """The groups of mutually exclusive events, by group name, members in order."""
        found: dict[str, list[Event]] = {}
        for event in self.events:
            if event.group is not None:
                found.setdefault(event.group, []).append(event)
        return {g: tuple(members) for g, members in found.items()}

    def check_param(self, node: str, name: str, value: Any) -> None:
        """Refuse ``value`` for parameter ``name`` of node ``node`` unless it conforms to the
        parameter's declared type (:func:`~petriflow.graph.conforms`, the check the runtime
        applies to every message); an untyped parameter takes anything.

        >>> spec = node(lambda x, *, level=0.5: x).spec
        >>> spec.check_param("k", "level", "high")
        >>> typed = NodeSpec("T", params=(Param(0.5, float, name="level"),))
        >>> typed.check_param("k", "level", "high")
        Traceback (most recent call last):
        ...
        petriflow.errors.GraphError: node 'k': parameter 'level' is declared float, got \
'high' (str); give a float [rule: param-type]
        """
        decl = next((p for p in self.params if p.name == name), None)
        if decl is None:
            known = ", ".join(p.name for p in self.params) or "none"
            raise GraphError(f"node {node!r} has no parameter {name!r}; its parameters are: "
                             f"{known} [rule: unknown-param]", node=node, port=name,
                             rule="unknown-param")
        if not conforms(value, decl.type):
            wanted = type_name(decl.type)
            raise GraphError(f"node {node!r}: parameter {name!r} is declared {wanted}, got "
                             f"{value!r} ({type(value).__name__}); give a {wanted} "
                             f"[rule: param-type]", node=node, port=name, rule="param-type")

    def describe_ports(self) -> str:
        """``its inputs are: a, b; its outputs are: out`` for error messages."""
        parts = []
        for kind in _KINDS:
            names = [p.name for p in getattr(self, kind)]
            if names:
                parts.append(f"its {kind} are: {', '.join(names)}")
        return "; ".join(parts) if parts else "it has no ports"


def _spec_error(cls_name: str, message: str, port: str | None, rule: str) -> GraphError:
    return GraphError(f"node type {cls_name!r}: {message}", node=cls_name, port=port, rule=rule)


def _slot_type(fn: Callable[..., Any], declared: Any) -> Any:
    if declared is not None:
        return declared
    try:
        hints = typing.get_type_hints(fn)
    except (NameError, TypeError):
        hints = {}
    names = [n for n in inspect.signature(fn).parameters if n != "self"]
    return hints.get(names[0], Any) if names else Any


def _collect(cls: type[Node]) -> NodeSpec:
    found: dict[str, list[Any]] = {k: [] for k in (*_KINDS, "params")}
    seen: dict[str, str] = {}
    buckets = {Input: "inputs", Output: "outputs", Slot: "slots", Event: "events"}
    for klass in reversed(cls.__mro__):
        for attr, value in vars(klass).items():
            decl: Any = None
            if isinstance(value, Port):
                decl = replace(value, name=attr)
                if isinstance(decl, Slot) and decl.handler is None and callable(
                        getattr(cls, attr, None)):
                    decl = replace(decl, handler=attr)
            elif isinstance(value, Param):
                decl = replace(value, name=attr)
            elif callable(value) and hasattr(value, "__petriflow_slot__"):
                decl = Slot(_slot_type(value, value.__petriflow_slot__), name=attr, handler=attr)
            if decl is None:
                continue
            bucket = "params" if isinstance(decl, Param) else buckets[type(decl)]
            for name, items in found.items():
                found[name] = [d for d in items if d.name != attr]
            found[bucket].append(decl)
            seen[attr] = bucket
    params: list[Param] = found["params"]
    for p in params:
        found["inputs"].append(Input(p.type, name=f"in_{p.name}", optional=True))
        found["outputs"].append(Output(p.type, name=f"out_{p.name}", emits="maybe"))
    names = [p.name for k in _KINDS for p in found[k]]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup is not None:
        raise _spec_error(cls.__name__, f"port {dup!r} is declared twice (a parameter "
                          f"declares in_<name> and out_<name>)", dup, "duplicate-port")
    has_process = callable(getattr(cls, "process", None))
    essential = bool(getattr(cls, "essential", False))
    activity: Activity = getattr(cls, "activity", "agnostic")
    if activity not in _ACTIVITY:
        raise _spec_error(cls.__name__, f"activity={activity!r} is not a contract; use one "
                          f"of: {', '.join(_ACTIVITY)}", None, "contract")
    forwards = getattr(cls, "forwards_activity", False)
    if not isinstance(forwards, bool):
        raise _spec_error(cls.__name__, f"forwards_activity={forwards!r} is not a contract; "
                          f"use True or False", None, "contract")
    if forwards and (activity != "agnostic" or not has_process):
        raise _spec_error(cls.__name__, f"forwards_activity=True needs a process method and "
                          f"activity='agnostic' (got activity={activity!r}): only what "
                          f"process emits forwards the modifier it received", None,
                          "contract")
    spec = NodeSpec(cls.__name__, tuple(found["inputs"]), tuple(found["outputs"]),
                    tuple(found["slots"]), tuple(found["events"]), tuple(params),
                    has_process, essential, activity, forwards)
    if not has_process:
        data = [p.name for p in (*spec.inputs, *spec.outputs)]
        if data:
            raise _spec_error(cls.__name__, f"ports {', '.join(data)} are synchronous but the "
                              f"type has no process method; give it one or use slots and "
                              f"events only", data[0], "no-process")
    handlers = spec.handlers()
    for event in spec.events:
        for h in event.triggered_by or ():
            if h not in handlers:
                raise _spec_error(cls.__name__, f"event {event.name!r} is triggered_by "
                                  f"{h!r}, which is no handler; its handlers are: "
                                  f"{', '.join(handlers) or 'none'}", event.name,
                                  "event-handler")
        if event.always and activity == "state":
            raise _spec_error(cls.__name__, f"event {event.name!r} is always=True, but a "
                              f"state node triggers its events only while active; declare "
                              f"it maybe (always=False)", event.name, "contract")
        if event.group is not None and event.group in names:
            raise _spec_error(cls.__name__, f"event {event.name!r}: group {event.group!r} "
                              f"has the name of a port; name groups apart from ports, as "
                              f"the net names its places after both", event.name,
                              "contract")
    return spec


class NodeContext(Protocol):
    """What a runtime installs on a node object it runs (see :meth:`Node.trigger`)."""

    @property
    def node_id(self) -> str:
        """The node's id in the running (flattened) graph."""

    @property
    def clock(self) -> Any:
        """The runtime's clock."""

    def trigger(self, event: str, value: Any) -> None:
        """Trigger ``event`` of the node from the running handler."""

    def publish(self, output: str, value: Any) -> None:
        """Set the message of ``output`` from the running ``process``."""

    def is_active(self) -> bool:
        """Whether the node is active (AFG)."""


class Node:
    """Base class of node types: declare ports as class attributes.

    The class attributes ``essential`` (the node must see ``⊥``), ``activity``
    (``"agnostic"``, ``"gate"``, ``"state"``) and ``forwards_activity`` complete the
    contract.  The declarations are read once into :attr:`spec`.

    While a runtime runs the node, handlers call :meth:`trigger`, :meth:`publish`,
    :meth:`is_active` and read :attr:`clock` and :attr:`node_id`; the runtime answers them
    through the :class:`NodeContext` it installs.  Outside a runtime they raise
    :class:`~petriflow.errors.RunError`.

    >>> class Blur(Node):
    ...     image = Input(int)
    ...     blurred = Output(int, emits="maybe")
    ...     def process(self, image): ...
    >>> Blur.spec.describe_ports()
    'its inputs are: image; its outputs are: blurred'
    >>> Blur().node_id
    Traceback (most recent call last):
    ...
    petriflow.errors.RunError: a Blur node is not running: node_id is there only while a \
runtime runs the node
    """

    spec: ClassVar[NodeSpec] = NodeSpec("Node", has_process=False)
    essential: ClassVar[bool] = False
    activity: ClassVar[str] = "agnostic"
    forwards_activity: ClassVar[bool] = False
    #: installed by the runtime that runs this object (None: not running)
    _petriflow_context: NodeContext | None = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.spec = _collect(cls)

    def __init__(self, **params: Any) -> None:
        known = {p.name: p.default for p in self.spec.params}
        unknown = sorted(set(params) - set(known))
        if unknown:
            raise GraphError(f"node type {self.spec.name!r} has no parameter {unknown[0]!r}; "
                             f"its parameters are: {', '.join(known) or 'none'}",
                             node=self.spec.name, rule="unknown-param")
        self.params = {**known, **params}

    def _context(self, what: str) -> NodeContext:
        ctx = self._petriflow_context
        if ctx is None:
            raise RunError(f"a {type(self).__name__} node is not running: {what} is there "
                           f"only while a runtime runs the node")
        return ctx

    def trigger(self, event: str, value: Any = None) -> None:
        """Trigger ``event`` (with message ``value``) from the running handler.

        The runtime fires the event once the net lets it, before the handler's ``to`` or
        ``done``; triggering an event the contract does not allow this handler raises
        :class:`~petriflow.errors.ContractError`.
        """
        self._context("trigger").trigger(event, value)

    def publish(self, output: str, value: Any) -> None:
        """Set the message of ``output`` from the running ``process`` (instead of
        returning it)."""
        self._context("publish").publish(output, value)

    def is_active(self) -> bool:
        """Whether the node is active now (AFG; ``False`` where there is no activity)."""
        return self._context("is_active").is_active()

    @property
    def clock(self) -> Any:
        """The clock of the runtime running the node (``clock.now()`` in seconds)."""
        return self._context("clock").clock

    @property
    def node_id(self) -> str:
        """The node's id in the running graph (``sub:k`` inside a sub-graph node)."""
        return self._context("node_id").node_id


def _function_node(fn: Callable[..., Any], emits: Emits, essential: bool) -> type[Node]:
    try:
        hints = typing.get_type_hints(fn)
    except (NameError, TypeError):
        hints = {}
    ns: dict[str, Any] = {"__doc__": fn.__doc__, "__module__": fn.__module__,
                          "__qualname__": fn.__qualname__, "essential": essential}
    inputs = []
    for p in inspect.signature(fn).parameters.values():
        tp = hints.get(p.name, Any)
        if p.kind is inspect.Parameter.KEYWORD_ONLY:
            ns[p.name] = Param(None if p.default is p.empty else p.default, tp)
        elif p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD):
            ns[p.name] = Input(tp, optional=p.default is not p.empty)
            inputs.append(p.name)
    result = hints.get("return", Any)
    if result is not type(None):
        parts = typing.get_args(result) if typing.get_origin(result) is tuple else ()
        if parts and Ellipsis not in parts:
            for i, tp in enumerate(parts):
                ns[f"out{i}"] = Output(tp, emits=emits)
        else:
            ns["out"] = Output(result, emits=emits)

    if any(isinstance(v, Param) for v in ns.values()):
        def process(self: Node, *args: Any) -> Any:
            return fn(*args, **self.params)
    else:
        def process(self: Node, *args: Any) -> Any:
            return fn(*args)  # nothing to pass but the messages: called on each of them

    ns["process"] = process
    ns["function"] = staticmethod(fn)
    return type(fn.__name__, (Node,), ns)


def node(fn: Callable[..., Any] | None = None, *, emits: Emits = "always",
         essential: bool = False) -> Any:
    """A node type from a function: positional arguments are inputs, keyword-only ones
    parameters, the return annotation the outputs.

    An argument with a default is an optional input; ``-> None`` declares no output,
    ``-> tuple[A, B]`` the outputs ``out0``, ``out1``, any other annotation the output
    ``out``.  ``emits`` is the outputs' contract.

    >>> @node
    ... def threshold(image: int, *, level: float = 0.5) -> bool:
    ...     return image > level
    >>> threshold.spec.describe_ports()
    'its inputs are: image, in_level; its outputs are: out, out_level'
    """
    if fn is None:
        return lambda f: _function_node(f, emits, essential)
    return _function_node(fn, emits, essential)
