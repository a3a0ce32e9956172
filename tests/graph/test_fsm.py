from __future__ import annotations

import pytest

from petriflow.errors import GraphError
from petriflow.graph import Event, Graph, Node, Slot


class Detector(Node):
    found = Event(triggered_by="process")
    lost = Event(triggered_by="process")

    def process(self): ...


class Motor(Node):
    go = Slot()
    halt = Slot()


def test_fsm_transitions_wait_for_events_and_states_emit_on_entry() -> None:
    g = Graph("mission")
    det, motor = g.add(Detector, "det"), g.add(Motor, "motor")
    fsm = g.fsm("ctl", states=["search", "drive", "done"], initial="search", final=["done"])
    t1 = fsm.transition("search", "drive", on=det.found)
    t2 = fsm.transition("drive", "search", on=det.lost)
    t3 = fsm.transition("drive", "search", on=det.found)
    fsm.on_entry("drive", motor.go)
    fsm.on_entry("search", motor.halt)
    assert [t.name for t in (t1, t2, t3)] == ["search->drive", "drive->search",
                                               "drive->search#2"]
    assert [r.label for r in fsm.triggers()] == ["det.found", "det.lost"]
    assert [r.label for r in fsm.emits()] == ["motor.halt", "motor.go"]  # by state
    assert g.fsms["ctl"] is fsm
    assert repr(fsm) == ("fsm('ctl', states=['search', 'drive', 'done'], initial='search', "
                         "final=['done'])")
    assert repr(t1) == "transition('search', 'drive', on=det.found, name='search->drive')"


def test_fsm_refusals_leave_it_unchanged() -> None:
    g = Graph("mission")
    det, motor = g.add(Detector, "det"), g.add(Motor, "motor")
    fsm = g.fsm("ctl", states=["a", "b"], initial="a")
    fsm.transition("a", "b", name="go")
    for mistake, rule in [
        (lambda: fsm.transition("a", "b", name="go"), "duplicate-id"),
        (lambda: fsm.transition("a", "c"), "fsm-state"),
        (lambda: fsm.transition("a", "b", on=motor.go), "fsm-trigger"),
        (lambda: fsm.on_entry("b", det.found), "fsm-emit"),
        (lambda: fsm.on_entry("b", Graph("other").add(Motor, "m").go), "fsm-emit"),
    ]:
        with pytest.raises(GraphError) as info:
            mistake()
        assert info.value.rule == rule
    assert len(fsm.transitions) == 1 and fsm.emits() == ()
    fsm.on_entry("b", motor.go)
    with pytest.raises(GraphError, match="duplicate-connection"):
        fsm.on_entry("b", motor.go)
    with pytest.raises(GraphError, match="distinct states"):
        g.fsm("x", states=["a", "a"], initial="a")
