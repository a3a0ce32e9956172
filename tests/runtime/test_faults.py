"""Node faults and contract breaches: each one is an incident under either policy, whatever
the node's code raises, returns or catches, and the record replays up to it."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator, Mapping
from typing import Any

import pytest

from petriflow.errors import ContractError, NodeError, RunError
from petriflow.graph import Event, Graph, Input, Node, Output, slot
from petriflow.runtime import Runtime, replay
from tests.common_nodes import Collect, Counter

SCHEDULERS = ["sequential", "threaded"]




class Mute(Exception):
    """An exception that cannot be printed."""

    def __str__(self) -> str:
        raise RuntimeError("no text")

    def __repr__(self) -> str:
        raise RuntimeError("no repr")


class Shy:
    """A value that cannot be printed."""

    def __repr__(self) -> str:
        raise ValueError("no repr")


class Two(Node):
    """Two outputs; on its third run it does what ``act`` says (a class attribute)."""

    x = Input(int)
    a = Output(int, emits="maybe")
    b = Output(object, emits="maybe")
    ping = Event(int, triggered_by="process")

    act: Any = None

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.runs = 0

    def process(self, x: int) -> Any:
        self.runs += 1
        if self.runs == 3:
            return type(self).act(self, x)
        return x, x


def _graph(act: Any) -> Graph:
    middle = type("Two", (Two,), {"act": staticmethod(act)})
    g = Graph("faults")
    src, mid = g.add(Counter, "src"), g.add(middle, "mid")
    g.connect(src.out, mid.x)
    g.connect(mid.a, g.add(Collect, "ca").x)
    g.connect(mid.b, g.add(Collect, "cb").x)
    return g


def _run(act: Any, policy: str, scheduler: str, steps: int = 2_000,
         ) -> tuple[Runtime, BaseException | None]:
    """Run the graph whose ``mid`` does ``act`` on its third run; the runtime and what
    :meth:`Runtime.run` raised (``None`` when it returned)."""
    rt = Runtime(_graph(act), on_error=policy, scheduler=scheduler)  # type: ignore[arg-type]
    raised: BaseException | None = None
    with rt:
        try:
            report = rt.run(steps=steps)
        except RunError as error:
            raised = error
        else:
            assert report.reason in ("steps", "dead")
    return rt, raised


def _raise(error: BaseException) -> Any:
    def act(node: Two, x: int) -> Any:
        raise error
    return act


def _returning(value: Any) -> Any:
    return lambda node, x: value


def _assert_one_incident(rt: Runtime, raised: BaseException | None, policy: str,
                         kind: str, error_type: type[RunError], match: str) -> None:
    """One incident of ``mid``; the policy applied; the record replays to the marking."""
    assert [(i.node, i.kind) for i in rt.incidents] == [("mid", kind)]
    incident = rt.incidents[0]
    assert match in incident.message, incident.message
    assert rt.record.incidents == (str(incident),)
    assert rt.profile()["mid"].count == 3 and rt.profile()["mid"].errors == 1
    if policy == "stop":
        assert isinstance(raised, error_type) and raised.node == "mid"
        assert str(raised) == incident.message and incident.action == "stopped"
        with pytest.raises(RunError, match="stopped after an error"):
            rt.run(steps=1)
    else:
        assert raised is None and incident.action == "disabled"
        assert rt.snapshot().nodes["mid"].state == "disabled"
        rt.run(steps=500)  # the node never runs again
        assert rt.profile()["mid"].count == 3
    assert replay(rt.net, rt.record) == rt.marking


# -- exceptions that cannot be printed ----------------------------------------------------

@pytest.mark.parametrize("scheduler", SCHEDULERS)
@pytest.mark.parametrize("policy", ["stop", "disable"])
@pytest.mark.parametrize(("error", "shown"), [
    (Mute(), "Mute: <unprintable>"),
    (ValueError(Shy()), "ValueError: <unprintable>"),  # str of its args raises
    (KeyError(Shy(), 3), "KeyError: <unprintable>"),
    (ValueError("x" * 10_000), "ValueError: " + "x" * 500 + "..."),
    (SystemExit(3), "SystemExit: 3"),
    (GeneratorExit(), "GeneratorExit"),
], ids=["str-raises", "arg-unprintable", "args-unprintable", "long-text", "SystemExit",
        "GeneratorExit"])
def test_an_exception_of_node_code_that_cannot_be_printed_is_an_incident(
        error: BaseException, shown: str, policy: str, scheduler: str) -> None:
    rt, raised = _run(_raise(error), policy, scheduler)
    _assert_one_incident(rt, raised, policy, "node-error", NodeError,
                         f"node 'mid' raised in process: {shown}")
    if raised is not None:
        assert raised.__cause__ is error


def test_a_slot_that_raises_an_unprintable_exception_is_named_with_its_slot() -> None:
    class Loud(Node):
        ping = Event(int, triggered_by="process")

        def process(self) -> None:
            self.trigger("ping", 1)

    class Deaf(Node):
        @slot
        def hear(self, value: int) -> None:
            raise Mute()

    g = Graph("slots")
    g.connect(g.add(Loud, "loud").ping, g.add(Deaf, "deaf").hear)
    rt = Runtime(g)
    with pytest.raises(NodeError, match=r"^node 'deaf' raised in slot 'hear': Mute: "
                                        r"<unprintable>$"):
        rt.run(steps=100)
    assert replay(rt.net, rt.record) == rt.marking


def test_a_node_whose_constructor_raises_something_unprintable_is_refused() -> None:
    class Broken(Node):
        def __init__(self, **params: Any) -> None:
            raise Mute()

        def process(self) -> None: ...

    g = Graph("broken")
    g.add(Broken, "b")
    with pytest.raises(NodeError, match=r"node 'b': creating Broken\(\*\*\{\}\) raised Mute: "
                                        r"<unprintable>"):
        Runtime(g)


def test_an_interrupt_in_node_code_stops_the_run_under_either_policy_and_goes_on_up() -> None:
    for policy in ("stop", "disable"):
        rt = Runtime(_graph(_raise(KeyboardInterrupt())), on_error=policy)  # type: ignore[arg-type]
        with pytest.raises(KeyboardInterrupt):
            rt.run(steps=2_000)
        assert [(i.node, i.action) for i in rt.incidents] == [("mid", "stopped")]
        assert "node 'mid' was interrupted in process" in rt.incidents[0].message
        with pytest.raises(RunError, match="stopped after an error"):
            rt.run(steps=1)
        assert replay(rt.net, rt.record) == rt.marking


# -- return values: unknown outputs, wrong shapes -------------------------------------------

class Unreadable(Mapping[str, int]):
    """A mapping whose items raise when read."""

    def __getitem__(self, key: str) -> int:
        raise Mute()

    def __iter__(self) -> Iterator[str]:
        return iter(["a"])

    def __len__(self) -> int:
        return 1


@pytest.mark.parametrize("scheduler", SCHEDULERS)
@pytest.mark.parametrize("policy", ["stop", "disable"])
@pytest.mark.parametrize(("value", "message"), [
    ({"bogus": 1}, "node 'mid' returned a message for output 'bogus', which it does not have; "
                   "its outputs are: a, b"),
    ({"a": 1, "b": 2, "c": 3}, "output 'c', which it does not have; its outputs are: a, b"),
    ({7: 1}, "output 7, which it does not have; its outputs are: a, b"),
    ({Shy(): 1}, "output <unprintable Shy>, which it does not have"),
    ([1, 2], "node 'mid' returned [1, 2] (list); with outputs a, b return a tuple of 2, a "
             "dict of some of them, or None"),
    ((1, 2, 3), "node 'mid' returned a tuple of 3; with outputs a, b return a tuple of 2"),
    ((1,), "returned a tuple of 1"),
    (5, "node 'mid' returned 5 (int)"),
    (Shy(), "node 'mid' returned <unprintable Shy> (Shy)"),
    (("one", 2), "node 'mid' sent 'one' (str) on output 'a', which is declared int"),
    ((Shy(), 2), "node 'mid' sent <unprintable Shy> (Shy) on output 'a'"),
    (Unreadable(), "which raised Mute: <unprintable> when read as its outputs a, b"),
])
def test_a_return_value_that_breaks_the_contract_is_an_incident(
        value: Any, message: str, policy: str, scheduler: str) -> None:
    rt, raised = _run(_returning(value), policy, scheduler)
    _assert_one_incident(rt, raised, policy, "contract", ContractError, message)
    # what the node sent before its breach arrived; nothing of the breaching run did
    assert rt.node("ca").seen == [1, 2] and rt.node("cb").seen == [1, 2]


def test_the_breach_names_the_output_it_does_not_have() -> None:
    _, raised = _run(_returning({"bogus": 1}), "stop", "sequential")
    assert isinstance(raised, ContractError) and (raised.node, raised.port) == ("mid", "bogus")


@pytest.mark.parametrize("value", [{}, {"a": 5}, {"b": Shy()}, None, (None, None)])
def test_a_dict_of_some_outputs_or_none_sends_bottom_on_the_others(value: Any) -> None:
    rt, raised = _run(_returning(value), "stop", "sequential", steps=300)
    assert raised is None and rt.incidents == ()
    assert rt.profile()["mid"].count > 3


# -- breaches the node's code caught --------------------------------------------------------

def _swallow(call: Any) -> Any:
    def act(node: Two, x: int) -> Any:
        with contextlib.suppress(ContractError):  # a node hiding its breach from the runtime
            call(node)
        return x, x
    return act


@pytest.mark.parametrize("scheduler", SCHEDULERS)
@pytest.mark.parametrize("policy", ["stop", "disable"])
@pytest.mark.parametrize(("call", "message"), [
    (lambda n: n.trigger("nope", 1), "node 'mid' has no event 'nope'; its events are: ping"),
    (lambda n: n.trigger(Shy()), "node 'mid' triggered <unprintable Shy>, which is no event"),
    (lambda n: n.trigger("ping", "loud"), "node 'mid' sent 'loud' (str) on event 'ping'"),
    (lambda n: n.publish("nope", 1), "node 'mid' has no output 'nope'; its outputs are: a, b"),
    (lambda n: n.publish(["a"], 1), "node 'mid' has no output ['a']"),
])
def test_a_breach_the_node_catches_is_still_an_incident(
        call: Any, message: str, policy: str, scheduler: str) -> None:
    rt, raised = _run(_swallow(call), policy, scheduler)
    _assert_one_incident(rt, raised, policy, "contract", ContractError, message)


class Grouped(Node):
    x = Input(int)
    left = Event(int, triggered_by="process", group="turn")
    right = Event(int, triggered_by="process", group="turn")
    tick = Event(triggered_by="process", always=True)

    mode = ""

    def process(self, x: int) -> None:
        if x < 3:
            self.trigger("tick")
            return
        try:
            if self.mode == "group":
                self.trigger("tick")
                self.trigger("left", 1)
                self.trigger("right", 2)
            else:
                self.trigger("tick")
                self.trigger("tick")
        except ContractError:
            pass


@pytest.mark.parametrize("policy", ["stop", "disable"])
@pytest.mark.parametrize(("mode", "message"), [
    ("group", "triggered event 'right' after 'left' in the same run"),
    ("twice", "triggered event 'tick' twice in one run"),
])
def test_a_caught_group_or_always_breach_is_still_an_incident(
        mode: str, message: str, policy: str) -> None:
    g = Graph("groups")
    mid = g.add(type("Grouped", (Grouped,), {"mode": mode}), "mid")
    g.connect(g.add(Counter, "src").out, mid.x)
    rt = Runtime(g, on_error=policy)  # type: ignore[arg-type]
    try:
        rt.run(steps=1_000)
    except ContractError as error:
        assert policy == "stop" and message in str(error)
    else:
        assert policy == "disable"
    assert [(i.node, i.kind, message in i.message) for i in rt.incidents] == \
        [("mid", "contract", True)]
    assert rt.profile()["mid"].count == 3
    assert replay(rt.net, rt.record) == rt.marking


@pytest.mark.parametrize("policy", ["stop", "disable"])
def test_a_trigger_from_outside_the_nodes_handlers_is_an_incident(policy: str) -> None:
    # as from a thread of the node's own that goes on after its handler returned
    rt = Runtime(_graph(lambda node, x: (x, x)), on_error=policy)  # type: ignore[arg-type]
    rt.run(steps=50)
    outside = threading.Thread(target=lambda: _swallow(lambda n: n.trigger("ping", 1))(
        rt.node("mid"), 0))
    outside.start()
    outside.join()
    with pytest.raises(ContractError, match="triggered event 'ping' outside its handlers"):
        rt.node("mid").trigger("ping", 2)
    count = rt.profile()["mid"].count
    try:
        rt.run(steps=500)
    except ContractError as error:
        assert policy == "stop" and "outside its handlers" in str(error)
    else:
        assert policy == "disable"
    # the first breach is the incident; the node was stopped before the second arrived
    assert [(i.node, i.kind, i.port) for i in rt.incidents] == [("mid", "contract", "ping")]
    assert rt.profile()["mid"].count == count
    assert replay(rt.net, rt.record) == rt.marking


def test_a_slot_returning_an_unprintable_value_breaks_its_contract() -> None:
    class Loud(Node):
        ping = Event(int, triggered_by="process")

        def process(self) -> None:
            self.trigger("ping", 1)

    class Answering(Node):
        @slot
        def hear(self, value: int) -> Shy:
            return Shy()

    g = Graph("slots")
    g.connect(g.add(Loud, "loud").ping, g.add(Answering, "ans").hear)
    rt = Runtime(g)
    with pytest.raises(ContractError, match=r"slot 'hear' returned <unprintable Shy>; a slot "
                                            r"sends by events") as info:
        rt.run(steps=100)
    assert (info.value.node, info.value.port) == ("ans", "hear")


# -- Ctrl-C ---------------------------------------------------------------------------------

class Interrupting(Node):
    """Sends itself SIGINT ``times`` times on its fifth run, as a user's Ctrl-C would."""

    x = Input(int)
    times = 1

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.runs = 0

    def process(self, x: int) -> None:
        self.runs += 1
        if self.runs == 5:
            for _ in range(self.times):
                signal.raise_signal(signal.SIGINT)


@pytest.fixture
def default_sigint() -> Iterator[None]:
    """Python's own SIGINT handler, as a program has it (a test runner may install its own)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _interrupting(times: int) -> Runtime:
    g = Graph("ctrlc")
    mid = g.add(type("Interrupting", (Interrupting,), {"times": times}), "mid")
    g.connect(g.add(Counter, "src").out, mid.x)
    return Runtime(g)


@pytest.mark.usefixtures("default_sigint")
def test_a_ctrl_c_ends_the_run_between_firings_so_the_record_replays_and_it_can_go_on() -> None:
    rt = _interrupting(1)
    with pytest.raises(KeyboardInterrupt):
        rt.run(steps=10_000)
    assert rt.incidents == () and rt.node("mid").runs == 5  # the handler under way finished
    assert replay(rt.net, rt.record) == rt.marking
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    rt.run(steps=200)
    assert rt.node("mid").runs > 5 and replay(rt.net, rt.record) == rt.marking


@pytest.mark.usefixtures("default_sigint")
def test_a_second_ctrl_c_interrupts_the_handler_that_does_not_return() -> None:
    rt = _interrupting(2)
    with pytest.raises(KeyboardInterrupt):
        rt.run(steps=10_000)
    assert [(i.node, i.action) for i in rt.incidents] == [("mid", "stopped")]
    assert "node 'mid' was interrupted in process" in rt.incidents[0].message
    assert replay(rt.net, rt.record) == rt.marking


class Alarm(Node):
    """A source that, on its first run, has another thread send SIGINT after ``delay``."""

    out = Output(int)
    delay = 0.0

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.timer: threading.Timer | None = None

    def process(self) -> int:
        if self.timer is None:
            self.timer = threading.Timer(self.delay, signal.raise_signal, (signal.SIGINT,))
            self.timer.start()
        return 1


@pytest.mark.parametrize("scheduler", SCHEDULERS)
@pytest.mark.usefixtures("default_sigint")
def test_a_ctrl_c_from_outside_at_any_moment_leaves_a_record_that_replays(
        scheduler: str) -> None:
    for delay in (0.0, 0.001, 0.003, 0.007, 0.015):
        g = Graph("ctrlc")
        alarm = type("Alarm", (Alarm,), {"delay": delay})
        g.connect(g.add(alarm, "src").out, g.add(Collect, "col").x)
        with Runtime(g, scheduler=scheduler) as rt:  # type: ignore[arg-type]
            with pytest.raises(KeyboardInterrupt):
                rt.run(steps=10**9)
            rt.node("src").timer.join()
            assert rt.incidents == () and replay(rt.net, rt.record) == rt.marking
