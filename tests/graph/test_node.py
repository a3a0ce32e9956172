from __future__ import annotations

from typing import Any

import pytest

from petriflow.errors import GraphError, RunError
from petriflow.graph import Event, Input, Node, NodeSpec, Output, Param, Slot, node, slot


class Pose:
    pass


class Path:
    pass


class PathPlanner(Node):
    goal = Input(Pose)
    grid = Input(object, optional=True)
    path = Output(Path, emits="maybe")
    no_path = Event(triggered_by="process")
    speed = Param(1.0, type=float)

    @slot
    def reset(self, value: int) -> None: ...

    def process(self, goal: Pose, grid: object) -> Path: ...


def test_class_declarations_become_a_spec() -> None:
    spec = PathPlanner.spec
    assert [p.name for p in spec.inputs] == ["goal", "grid", "in_speed"]
    assert [p.name for p in spec.outputs] == ["path", "out_speed"]
    assert spec.inputs[2] == Input(float, name="in_speed", optional=True)
    assert spec.outputs[1] == Output(float, name="out_speed", emits="maybe")
    assert spec.slots == (Slot(int, name="reset", handler="reset"),)
    assert spec.events == (Event(name="no_path", triggered_by=("process",)),)
    assert spec.has_process and not spec.essential and spec.activity == "agnostic"
    assert spec.handlers() == ("process", "reset")


def test_subclasses_inherit_and_override_declarations() -> None:
    class Strict(PathPlanner):
        essential = True
        path = Output(Path)

    assert Strict.spec.port("path") == Output(Path, name="path")
    assert Strict.spec.essential
    assert [p.name for p in Strict.spec.inputs] == ["goal", "grid", "in_speed"]


def test_event_default_handlers_are_all() -> None:
    class Both(Node):
        e = Event()
        s = Slot()

        def process(self): ...

    assert Both.spec.triggers(Both.spec.events[0]) == ("process", "s")


def test_a_type_without_process_has_only_slots_and_events() -> None:
    class Logger(Node):
        log = Slot(str)
        flushed = Event(triggered_by="log")

    assert not Logger.spec.has_process
    with pytest.raises(GraphError, match="no process method"):
        type("Bad", (Node,), {"x": Output(int)})


def test_function_node_ports_from_the_signature() -> None:
    @node
    def threshold(image: int, mask: Any = None, *, level: float = 0.5) -> bool:
        """Threshold an image."""
        return image > level

    spec = threshold.spec
    assert isinstance(spec, NodeSpec) and spec.name == "threshold"
    assert spec.inputs == (Input(int, name="image"), Input(Any, name="mask", optional=True),
                           Input(float, name="in_level", optional=True))
    assert spec.outputs == (Output(bool, name="out"), Output(float, name="out_level",
                                                              emits="maybe"))
    assert threshold.__doc__ == "Threshold an image."
    assert threshold(level=0.2).process(1, None) is True
    assert threshold().params == {"level": 0.5}


def test_function_node_outputs_tuple_none_and_contract() -> None:
    @node(emits="maybe", essential=True)
    def split(x: int) -> tuple[int, str]: ...

    @node
    def sink(x: int) -> None: ...

    assert [(o.name, o.type, o.emits) for o in split.spec.outputs] == [
        ("out0", int, "maybe"), ("out1", str, "maybe")]
    assert split.spec.essential
    assert sink.spec.outputs == ()


def test_instances_check_their_parameters() -> None:
    assert PathPlanner(speed=2.0).params == {"speed": 2.0}
    with pytest.raises(GraphError, match="has no parameter 'sped'; its parameters are: speed"):
        PathPlanner(sped=2.0)


def test_event_groups_and_forwarding_are_part_of_the_spec() -> None:
    class State(Node):
        activity = "state"
        left = Event(group="turn")
        right = Event(group="turn")
        stop = Event()

        def process(self) -> None: ...

    class Relay(Node):
        forwards_activity = True
        x = Input(int)
        out = Output(int)

        def process(self, x: int) -> int: ...

    assert State.spec.groups() == {"turn": (Event(name="left", group="turn"),
                                            Event(name="right", group="turn"))}
    assert not State.spec.forwards_activity and Relay.spec.forwards_activity


@pytest.mark.parametrize(("attrs", "message", "port"), [
    ({"activity": "state", "e": Event(always=True)}, "a state node triggers", "e"),
    ({"e": Event(group="out"), "out": Output(int)}, "group 'out' has the name of a port",
     "e"),
    ({"forwards_activity": True, "activity": "gate"}, "forwards_activity=True needs", None),
    ({"forwards_activity": "yes"}, "forwards_activity='yes' is not a contract", None),
])
def test_contract_declarations_are_checked(attrs: dict[str, Any], message: str,
                                           port: str | None) -> None:
    with pytest.raises(GraphError, match=message) as info:
        type("Bad", (Node,), {**attrs, "process": lambda self: None})
    assert (info.value.rule, info.value.port) == ("contract", port)


def test_a_slot_only_type_cannot_forward_activity() -> None:
    with pytest.raises(GraphError, match="needs a process method"):
        type("Bad", (Node,), {"forwards_activity": True})


def test_the_node_api_outside_a_runtime_says_the_node_is_not_running() -> None:
    class Talker(Node):
        e = Event()
        out = Output(int)

        def process(self) -> None: ...

    talker = Talker()
    calls = [lambda: talker.trigger("e"), lambda: talker.publish("out", 1),
             talker.is_active, lambda: talker.clock, lambda: talker.node_id]
    for name, call in zip(("trigger", "publish", "is_active", "clock", "node_id"), calls,
                          strict=True):
        with pytest.raises(RunError, match=f"a Talker node is not running: {name} is there"):
            call()
