from __future__ import annotations

from typing import Any

import pytest

from petriflow.errors import GraphError
from petriflow.graph import Event, Input, Node, Output, Param, Slot, slot


def test_reprs_read_like_the_declarations() -> None:
    assert repr(Input(int, optional=True)) == "Input(int, optional=True)"
    assert repr(Output(str, emits="maybe", deactivates=True)) == (
        "Output(str, emits='maybe', deactivates=True)")
    assert repr(Slot()) == "Slot(Any)"
    assert repr(Event(int, triggered_by=["process", "reset"])) == (
        "Event(int, triggered_by=('process', 'reset'))")
    assert repr(Param(3, type=int)) == "Param(3, type=int)"


def test_declarations_are_frozen_values() -> None:
    port = Input(int)
    with pytest.raises(AttributeError):
        port.optional = True  # type: ignore[misc]
    assert Input(int) == Input(int) and Input(int) != Input(int, optional=True)


def test_output_contract_is_checked() -> None:
    with pytest.raises(GraphError, match="use one of: always, maybe, never"):
        Output(int, emits="sometimes")  # type: ignore[arg-type]


def test_slot_decorator_with_and_without_type() -> None:
    class Counter(Node):
        @slot
        def reset(self, value: int) -> None: ...

        @slot(str)
        def rename(self, value: Any) -> None: ...

        @slot
        def poke(self) -> None: ...

    slots = {s.name: s for s in Counter.spec.slots}
    assert slots["reset"] == Slot(int, name="reset", handler="reset")
    assert slots["rename"].type is str
    assert slots["poke"].type is Any


def test_event_contract_always_and_group() -> None:
    assert Event(always=True).always and not Event().always
    assert Event(group="choice").group == "choice" and Event().group is None
    assert repr(Event(int, group="g")) == "Event(int, group='g')"
    with pytest.raises(GraphError, match="always=1 is not a contract") as info:
        Event(always=1)  # type: ignore[arg-type]
    assert info.value.rule == "contract"
    with pytest.raises(GraphError, match="group='a b' must be an identifier"):
        Event(group="a b")
    with pytest.raises(GraphError, match="always=True in group 'g'"):
        Event(always=True, group="g")
