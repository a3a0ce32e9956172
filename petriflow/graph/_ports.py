"""Port and parameter declarations, written once on a node type.

A declaration is a frozen value; the node type names it after the attribute it is bound to
(``goal = Input(Pose)`` declares the input ``goal``).  The four kinds are those of CS::APEX:
synchronous inputs and outputs, asynchronous slots and events.  A declaration also carries
its part of the node's contract (SEMANTICS.md section 7): whether an output always emits a
message, maybe emits one (else ``⊥``) or never does; which handlers may trigger an event;
whether an input is optional; whether a port deactivates the node it reaches; whether an
event is always triggered and which events are mutually exclusive.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, TypeVar

from petriflow.errors import GraphError
from petriflow.graph._types import type_name

__all__ = ["Event", "Input", "Output", "Param", "Port", "Slot", "slot"]

Emits = Literal["always", "maybe", "never"]
_EMITS = ("always", "maybe", "never")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _args(pairs: list[tuple[str, object, object]]) -> str:
    return "".join(f", {k}={v!r}" for k, v, default in pairs if v != default)


@dataclass(frozen=True, slots=True, repr=False)
class Port:
    """What every port declaration has: a message ``type`` and, once bound, a ``name``."""

    type: Any = Any
    name: str = ""
    kind: ClassVar[str] = "port"

    def _extra(self) -> list[tuple[str, object, object]]:
        return []

    def __repr__(self) -> str:
        head = type_name(self.type)
        return f"{type(self).__name__}({head}{_args(self._extra())})"


@dataclass(frozen=True, slots=True, repr=False)
class Input(Port):
    """A synchronous input: the node processes once every connected input holds a token.

    An ``optional`` input need not be connected (it then does not exist for the net), and a
    ``⊥`` on it does not keep the node from processing.

    >>> Input(int, optional=True)
    Input(int, optional=True)
    """

    optional: bool = False
    kind: ClassVar[str] = "input"

    def _extra(self) -> list[tuple[str, object, object]]:
        return [("optional", self.optional, False)]


@dataclass(frozen=True, slots=True, repr=False)
class Output(Port):
    """A synchronous output: one token per processing, a message or ``⊥``.

    ``emits`` is the contract: ``"always"`` a message, ``"maybe"`` a message or ``⊥``,
    ``"never"`` only ``⊥``.  A ``deactivates`` output gives its messages on active
    connections the modifier -1 (chapter 7).

    >>> Output(str, emits="maybe")
    Output(str, emits='maybe')
    """

    emits: Emits = "always"
    deactivates: bool = False
    kind: ClassVar[str] = "output"

    def __post_init__(self) -> None:
        if self.emits not in _EMITS:
            raise GraphError(f"output emits={self.emits!r} is not a contract; use one of: "
                             f"{', '.join(_EMITS)}", port=self.name or None, rule="contract")

    def _extra(self) -> list[tuple[str, object, object]]:
        return [("emits", self.emits, "always"), ("deactivates", self.deactivates, False)]


@dataclass(frozen=True, slots=True, repr=False)
class Slot(Port):
    """An asynchronous input: its handler runs once per arriving token, then notifies.

    ``handler`` names the method the runtime calls (``None``: the method named like the
    slot).  Declare one as an attribute, ``reset = Slot(int)``, or decorate the handler with
    :func:`slot`.

    >>> Slot(int)
    Slot(int)
    """

    handler: str | None = None
    kind: ClassVar[str] = "slot"

    def _extra(self) -> list[tuple[str, object, object]]:
        return [("handler", self.handler, None)]


@dataclass(frozen=True, slots=True, repr=False)
class Event(Port):
    """An asynchronous output a handler may trigger while it runs.

    ``triggered_by`` names the handlers that may trigger it (``"process"`` or slot names);
    ``None`` means every handler.  A ``deactivates`` event gives its tokens on active
    connections the modifier -1.

    ``always`` events are triggered exactly once by every run of each handler that may
    trigger them (a run of ``process`` skipped for ``⊥`` runs no code and triggers
    nothing); the others *maybe*.  Events sharing a ``group`` are mutually exclusive: a
    handler run triggers at most one of them, at most once (SEMANTICS.md sections 7, 9).

    >>> Event(triggered_by="process")
    Event(Any, triggered_by=('process',))
    >>> Event(str, group="choice"), Event(always=True)
    (Event(str, group='choice'), Event(Any, always=True))
    """

    #: a single handler name may be given as a string; it is stored as a 1-tuple
    triggered_by: tuple[str, ...] | str | None = None
    deactivates: bool = False
    always: bool = False
    group: str | None = None
    kind: ClassVar[str] = "event"

    def __post_init__(self) -> None:
        if isinstance(self.triggered_by, str):
            object.__setattr__(self, "triggered_by", (self.triggered_by,))
        elif self.triggered_by is not None:
            object.__setattr__(self, "triggered_by", tuple(self.triggered_by))
        where = self.name or None
        if not isinstance(self.always, bool):
            raise GraphError(f"event always={self.always!r} is not a contract; use True "
                             f"(triggered on every run) or False (maybe)", port=where,
                             rule="contract")
        if self.group is not None and not (isinstance(self.group, str)
                                           and _IDENT.match(self.group)):
            raise GraphError(f"event group={self.group!r} must be an identifier naming the "
                             f"group of mutually exclusive events", port=where,
                             rule="contract")
        if self.always and self.group is not None:
            raise GraphError(f"event always=True in group {self.group!r}: a handler that "
                             f"must trigger it could never trigger another member; drop "
                             f"one of the two", port=where, rule="contract")

    def _extra(self) -> list[tuple[str, object, object]]:
        return [("triggered_by", self.triggered_by, None),
                ("deactivates", self.deactivates, False), ("always", self.always, False),
                ("group", self.group, None)]


@dataclass(frozen=True, slots=True, repr=False)
class Param:
    """A node parameter with a ``default``; it shows as ports ``in_<name>``/``out_<name>``.

    As in CS::APEX a parameter can be set from the data flow through the optional input
    ``in_<name>`` and published on the output ``out_<name>`` (which emits only when
    connected, as every output).

    >>> Param(0.5)
    Param(0.5)
    """

    default: Any = None
    type: Any = field(default=Any)
    name: str = ""

    def __repr__(self) -> str:
        extra = "" if self.type is Any else f", type={type_name(self.type)}"
        return f"Param({self.default!r}{extra})"


F = TypeVar("F", bound=Callable[..., Any])


def slot(arg: Any = None) -> Any:
    """Declare a method as a slot handler: ``@slot`` or ``@slot(MessageType)``.

    Without a type, the annotation of the handler's message argument gives it.

    >>> from petriflow.graph import Node
    >>> class Counter(Node):
    ...     @slot
    ...     def reset(self, value: int) -> None: ...
    >>> Counter.spec.slots
    (Slot(int, handler='reset'),)
    """

    def mark(fn: F, tp: Any) -> F:
        fn.__petriflow_slot__ = tp  # type: ignore[attr-defined]
        return fn

    if callable(arg) and not isinstance(arg, type):
        return mark(arg, None)

    def decorate(fn: F) -> F:
        return mark(fn, arg)

    return decorate
