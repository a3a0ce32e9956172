"""Fuzzing the runtime with node code that breaks its contract in random ways.

A ``Chaos`` node plays a script drawn by hypothesis: per run of a handler, some triggers
and publishes, then a return value or an exception.  Each scripted run is built either
to keep the node's contract or to break it in one known way (an unknown output, a wrong
shape or type, an event it may not trigger or triggers twice, two events of a group, a
missed ``always`` event, a breach it catches itself, an exception that cannot be printed,
``SystemExit`` ...), so the test knows which run must end in an incident and of which
kind.  Under both schedulers and both policies: the first breaching run is the node's last
run, it is the run's one incident, ``stop`` raises it and ``disable`` goes on without the
node, and the record replays to the runtime's marking (and survives a JSON round trip).

``FUZZ_EXAMPLES=N`` sets the number of examples (a campaign); with
``--hypothesis-show-statistics`` pytest prints the outcomes counted by ``event``.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from petriflow.errors import ContractError, NodeError, RunError
from petriflow.graph import Event, Graph, Input, Node, Output, slot
from petriflow.runtime import Record, Runtime, SimClock, replay
from tests.common_nodes import Collect, Counter

EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "30"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# -- values and exceptions nobody can print ----------------------------------------------

class Shy:
    def __repr__(self) -> str:
        raise ValueError("no repr")


class Mute(Exception):
    def __str__(self) -> str:
        raise RuntimeError("no str")


class Odd(Exception):
    def __str__(self) -> str:
        return 5  # type: ignore[return-value]  # str() of it raises TypeError


class Stop(BaseException):
    """Neither an Exception nor one of Python's own: still the node's failure."""


class Unreadable(Mapping[str, int]):
    def __getitem__(self, key: str) -> int:
        raise Mute()

    def __iter__(self) -> Iterator[str]:
        return iter(["a"])

    def __len__(self) -> int:
        return 1


EXCEPTIONS: list[Callable[[], BaseException]] = [
    lambda: ValueError("boom"), Mute, Odd, lambda: ValueError(Shy()), lambda: KeyError(Shy()),
    lambda: RuntimeError("x" * 5_000), lambda: SystemExit(2), GeneratorExit, Stop,
    RecursionError, lambda: ContractError("a node raising the runtime's own error"),
]

#: process return values that break the contract of Chaos (outputs a: maybe int, b: always)
BAD_RETURNS: list[Callable[[], Any]] = [
    lambda: {"bogus": 1}, lambda: {"a": 1, "b": 2, "c": 3}, lambda: {7: 1},
    lambda: {Shy(): 1}, lambda: [1, 2], lambda: (1, 2, 3), lambda: (1,), lambda: 5,
    Shy, lambda: ("one", 2), lambda: (Shy(), 2), Unreadable, lambda: None,
    lambda: {"a": 1}, lambda: (1, None), lambda: {"b": None},
]


# -- the script ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Call:
    """One scripted run of a handler: ``ops`` in order; ``kind`` is the incident it must
    end in (``None``: it keeps the contract)."""

    ops: tuple[tuple[Any, ...], ...]
    kind: str | None
    #: how it breaks the contract, for the statistics of a campaign
    label: str = ""


def _good_value() -> st.SearchStrategy[Any]:
    return st.one_of(st.integers(), st.text(max_size=4), st.builds(Shy),
                     st.lists(st.integers(), max_size=3), st.just(True))


@st.composite
def process_calls(draw: st.DrawFn) -> Call:
    a = draw(st.one_of(st.none(), st.integers(-5, 5), st.booleans()))
    b = draw(_good_value())
    ending = draw(st.sampled_from(["tuple", "dict", "dict-b", "publish"]))
    finish: list[tuple[Any, ...]]
    if ending == "publish":
        finish = [("publish", "a", a, False), ("publish", "b", b, False), ("return", None)]
    else:
        finish = [("return", {"tuple": (a, b), "dict": {"a": a, "b": b},
                              "dict-b": {"b": b}}[ending])]
    prefix: list[tuple[Any, ...]] = [("trigger", "tick", None, False)]
    member = draw(st.sampled_from([None, "e1", "e2"]))
    if member is not None:
        prefix.insert(draw(st.integers(0, 1)), ("trigger", member, draw(st.integers()), False))
    breach = draw(st.sampled_from([None, None, "miss-tick", "trigger", "group", "publish",
                                   "both", "return", "raise"]))
    swallow = draw(st.booleans())
    if breach is None:
        return Call((*prefix, *finish), None)
    if breach == "miss-tick":
        return Call((*[op for op in prefix if op[1] != "tick"], *finish), "contract",
                    "missed an always event")
    if breach == "trigger":
        name, value = draw(st.sampled_from([
            ("nope", 1), (3, 1), (None, 1), ("back", 1), ("tick", None), ("e1", "loud"),
            ("e2", [1]), ("a", 1)]))
        if name in ("e1", "e2"):  # a wrong value type: no group member before it
            prefix = [op for op in prefix if op[1] not in ("e1", "e2")]
        op = ("trigger", name, value, swallow)
        return Call((*prefix, op, *finish), "contract",
                    f"bad trigger{' (caught)' if swallow else ''}")
    if breach == "group":
        prefix = [op for op in prefix if op[1] not in ("e1", "e2")]
        first, second = draw(st.sampled_from([("e1", "e2"), ("e2", "e1"), ("e1", "e1")]))
        return Call((*prefix, ("trigger", first, 1, False), ("trigger", second, 2, swallow),
                     *finish), "contract", f"group breach{' (caught)' if swallow else ''}")
    if breach == "publish":
        name = draw(st.sampled_from(["nope", 3, ("a",), "tick"]))
        return Call((*prefix, ("publish", name, 1, swallow), *finish), "contract",
                    f"bad publish{' (caught)' if swallow else ''}")
    if breach == "both":
        return Call((*prefix, ("publish", "b", b, False), ("return", (a, b))), "contract",
                    "published and returned")
    if breach == "return":
        return Call((*prefix, ("return", draw(st.sampled_from(BAD_RETURNS))())), "contract",
                    "bad return value")
    return Call((*prefix, ("raise", draw(st.sampled_from(EXCEPTIONS)))), "node-error",
                "raised")


@st.composite
def slot_calls(draw: st.DrawFn) -> Call:
    good = [("trigger", "back", draw(st.integers()), False)] * draw(st.integers(0, 2))
    breach = draw(st.sampled_from([None, None, "trigger", "return", "raise"]))
    if breach is None:
        return Call((*good, ("return", None)), None)
    if breach == "trigger":
        name = draw(st.sampled_from(["tick", "e1", "nope", "b"]))
        swallow = draw(st.booleans())
        return Call((*good, ("trigger", name, 1, swallow), ("return", None)), "contract",
                    f"slot: bad trigger{' (caught)' if swallow else ''}")
    if breach == "return":
        value = draw(st.one_of(st.integers(), st.builds(Shy), st.just(False)))
        return Call((*good, ("return", value)), "contract", "slot: returned a value")
    return Call((*good, ("raise", draw(st.sampled_from(EXCEPTIONS)))), "node-error",
                "slot: raised")


# -- the graph ------------------------------------------------------------------------------


class Pinger(Node):
    ping = Event(int, triggered_by="process")

    def process(self) -> None:
        self.trigger("ping", 1)



class Ear(Node):
    @slot
    def hear(self, value: Any) -> None: ...


class Chaos(Node):
    x = Input(int)
    a = Output(int, emits="maybe")
    b = Output(object)
    e1 = Event(int, triggered_by="process", group="g")
    e2 = Event(int, triggered_by="process", group="g")
    tick = Event(triggered_by="process", always=True)
    back = Event(int, triggered_by="poke")

    script: tuple[Call, ...] = ()
    slot_script: tuple[Call, ...] = ()

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.log: list[Call] = []
        self.runs = {"process": 0, "poke": 0}

    def _play(self, handler: str, script: tuple[Call, ...], good: Call) -> Any:
        i = self.runs[handler]
        self.runs[handler] += 1
        call = script[i] if i < len(script) else good
        self.log.append(call)
        for op in call.ops:
            if op[0] == "return":
                return op[1]
            if op[0] == "raise":
                raise op[1]()
            _, name, value, swallow = op
            act = self.trigger if op[0] == "trigger" else self.publish
            if swallow:
                with contextlib.suppress(ContractError):
                    act(name, value)
            else:
                act(name, value)
        raise AssertionError(f"a scripted call without an end: {call}")

    def process(self, x: int) -> Any:
        return self._play("process", self.script, GOOD_PROCESS)

    @slot
    def poke(self, value: int) -> None:
        return self._play("poke", self.slot_script, GOOD_SLOT)  # type: ignore[func-returns-value]


GOOD_PROCESS = Call((("trigger", "tick", None, False), ("return", (1, 2))), None)
GOOD_SLOT = Call((("return", None),), None)


def chaos_graph(script: tuple[Call, ...], slot_script: tuple[Call, ...]) -> Graph:
    chaos = type("Chaos", (Chaos,), {"script": script, "slot_script": slot_script})
    g = Graph("chaos")
    src, k = g.add(Counter, "src"), g.add(chaos, "chaos")
    g.connect(src.out, k.x)
    g.connect(k.a, g.add(Collect, "ka").x)
    g.connect(k.b, g.add(Collect, "kb").x)
    g.connect(k.e1, g.add(Ear, "ear1").hear)
    g.connect(k.tick, g.add(Ear, "ear2").hear)
    g.connect(k.back, g.add(Ear, "ear3").hear)
    g.connect(g.add(Pinger, "pinger").ping, k.poke)
    return g


@FUZZ
@given(st.lists(process_calls(), max_size=6).map(tuple),
       st.lists(slot_calls(), max_size=6).map(tuple),
       st.sampled_from(["sequential", "threaded"]), st.sampled_from(["stop", "disable"]),
       st.integers(0, 2**16))
def test_every_breach_of_random_node_code_is_a_reported_incident(
        script: tuple[Call, ...], slot_script: tuple[Call, ...], scheduler: str, policy: str,
        seed: int) -> None:
    rt = Runtime(chaos_graph(script, slot_script), scheduler=scheduler,  # type: ignore[arg-type]
                 on_error=policy, seed=seed, clock=SimClock())  # type: ignore[arg-type]
    raised: RunError | None = None
    with rt:
        try:
            report = rt.run(steps=250)
        except RunError as error:
            raised = error
        else:
            assert report.reason in ("steps", "dead")
        log = rt.node("chaos").log
        bad = next((i for i, call in enumerate(log) if call.kind is not None), None)
        if bad is None:
            event("kept the contract")
            assert rt.incidents == () and raised is None
        else:
            kind = log[bad].kind
            event(f"{log[bad].label}, {policy}")
            assert bad == len(log) - 1, "the node ran again after its breach"
            assert [(i.node, i.kind) for i in rt.incidents] == [("chaos", kind)], rt.incidents
            incident = rt.incidents[0]
            assert incident.message.startswith("node 'chaos'")
            if policy == "stop":
                expected = NodeError if kind == "node-error" else ContractError
                assert isinstance(raised, expected) and raised.node == "chaos"
                assert str(raised) == incident.message and incident.action == "stopped"
            else:
                assert raised is None and incident.action == "disabled"
                assert rt.snapshot().nodes["chaos"].state == "disabled"
                rt.run(steps=100)
                assert len(rt.node("chaos").log) == len(log)
        record = rt.record
        assert record.incidents == tuple(str(i) for i in rt.incidents)
        assert replay(rt.net, record) == rt.marking
        assert Record.from_json(record.to_json()) == record
