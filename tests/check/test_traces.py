"""Traces and markings explained in graph terms."""

from __future__ import annotations

import pytest

from petriflow.check import Trace, Verdict, explain_marking, explain_trace, find_deadlock_por
from petriflow.nets import Net, NetBuilder, fire_sequence

C = "camera.image->gray.in"


def two_nodes(*, roles: bool = True, event: bool = False) -> Net:
    """``camera`` (a source) feeding ``gray`` (a sink), as SEMANTICS.md sections 2-3 say.

    ``event`` gives ``camera`` an event ``e`` (its places read by ``camera/ti``) whose
    notification never comes back, so the graph deadlocks.
    """
    b = NetBuilder("two")

    def place(name: str, tokens: int = 0) -> None:
        element, _, role = name.rpartition("/")
        b.place(name, tokens=tokens, role=role if roles else None,
                element=element if roles else None)

    def transition(name: str, pre: list[str], post: list[str], read: tuple[str, ...] = ()) -> None:
        element, _, role = name.rpartition("/")
        b.transition(name, role=role.partition("[")[0] if roles else None,
                     element=element if roles else None)
        for p in pre:
            b.arc(p, name)
        for p in post:
            b.arc(name, p)
        for p in read:
            b.read_arc(p, name)

    for k in ("camera", "gray"):
        place(f"{k}/enabled", 1)
        place(f"{k}/lock", 1)
        place(f"{k}/busy")
        place(f"{k}/sent")
    place("gray/notify")
    for role in ("in", "buf", "out", "nin", "nback", "nout"):
        place(f"{C}/{role}")
    place(f"{C}/enabled", 1)
    reads: tuple[str, ...] = ()
    if event:
        place("camera.e/enabled", 1)
        place("camera.e/sent")
        reads = ("camera.e/enabled",)
        transition("camera.e/fire[process]", ["camera.e/enabled"], ["camera.e/sent"],
                   ("camera/busy",))
    transition("camera/ti", ["camera/enabled", "camera/lock"], ["camera/busy"], reads)
    transition("camera/to", ["camera/busy"], [f"{C}/in", "camera/lock", "camera/sent"])
    transition("camera/no", ["camera/sent", f"{C}/nout"], ["camera/enabled"])
    transition(f"{C}/i", [f"{C}/in", f"{C}/enabled"], [f"{C}/buf"])
    transition(f"{C}/o", [f"{C}/buf"], [f"{C}/out"])
    transition(f"{C}/no", [f"{C}/nin"], [f"{C}/nback"])
    transition(f"{C}/ni", [f"{C}/nback"], [f"{C}/enabled", f"{C}/nout"])
    transition("gray/ti", [f"{C}/out", "gray/enabled", "gray/lock"], ["gray/busy"])
    transition("gray/to", ["gray/busy"], ["gray/lock", "gray/sent"])
    transition("gray/no", ["gray/sent"], ["gray/enabled", "gray/notify"])
    transition("gray/ni", ["gray/notify"], [f"{C}/nin"])
    return b.build()


def trace_of(net: Net, names: list[str]) -> Trace:
    steps = tuple(net.transition_id(n) for n in names)
    return Trace(net, steps, fire_sequence(net, steps))


ROUND = ["camera/ti", "camera/to", f"{C}/i", f"{C}/o", "gray/ti", "gray/to", "gray/no",
         "gray/ni", f"{C}/no", f"{C}/ni", "camera/no"]


@pytest.mark.parametrize("roles", [True, False])
def test_a_round_reads_in_graph_terms(roles: bool) -> None:
    net = two_nodes(roles=roles)
    assert explain_trace(trace_of(net, ROUND)) == [
        "1. camera started processing  (camera/ti)",
        "2. camera processed  (camera/to)",
        f"3. connection {C} took the message  ({C}/i)",
        f"4. connection {C} delivered  ({C}/o)",
        "5. gray started processing  (gray/ti)",
        "6. gray processed  (gray/to)",
        "7. gray was notified  (gray/no)",
        "8. gray notified its inputs  (gray/ni)",
        f"9. connection {C} passed a notification back  ({C}/no)",
        f"10. connection {C} notified camera  ({C}/ni)",
        "11. camera was notified  (camera/no)",
    ]


def test_markings_along_the_round() -> None:
    net = two_nodes()
    assert explain_marking(net, net.initial) == [
        "node camera is ready to process",
        f"node gray holds its lock and waits for input on {C}",
    ]
    assert explain_marking(net, trace_of(net, ROUND[:1]).final) == [
        "node camera is processing",
        f"node gray holds its lock and waits for input on {C}",
    ]
    assert explain_marking(net, trace_of(net, ROUND[:3]).final) == [
        "node camera waits for notifications from gray",
        f"node gray holds its lock and waits for input on {C}",
        f"connection {C} is full",
    ]
    assert explain_marking(net, trace_of(net, ROUND[:4]).final)[1:] == [
        "node gray is ready to process",
        f"connection {C} delivered; the message waits at gray.in",
    ]
    assert explain_marking(net, trace_of(net, ROUND[:8]).final)[2:] == [
        f"connection {C} carries a notification back to camera",
    ]
    assert explain_marking(net, trace_of(net, ROUND[:10]).final)[2:] == [
        f"connection {C} has notified camera",
    ]


def test_a_deadlock_with_an_event_is_explained() -> None:
    net = two_nodes(event=True)
    result = find_deadlock_por(net)
    assert result.verdict is Verdict.VIOLATED and result.trace is not None
    steps = explain_trace(result.trace)
    assert "event camera.e triggered (by process)  (camera.e/fire[process])" in [
        s.split(". ", 1)[1] for s in steps
    ]
    lines = explain_marking(net, result.trace.final)
    assert "node camera waits until event camera.e may fire again" in lines
    assert "event camera.e waits for its notification" in lines


def test_nets_without_roles_or_known_names_fall_back_to_plain_names() -> None:
    net = Net.from_arcs(pre={"go": ["a"]}, post={"go": {"b": 2}}, initial={"a": 1})
    trace = trace_of(net, ["go"])
    assert explain_trace(trace) == ["1. go fired"]
    assert explain_marking(net, trace.final) == ["place b holds 2 tokens"]


def test_colour_variants_read_as_their_logical_element() -> None:
    b = NetBuilder()
    b.place(f"{C}/buf[B]", role="buf", element=C, logical=f"{C}/buf", colour="B", tokens=1)
    b.place(f"{C}/out[B]", role="out", element=C, logical=f"{C}/out", colour="B")
    b.transition(f"{C}/o[B]", role="o", element=C, logical=f"{C}/o", colour="B")
    b.arc(f"{C}/buf[B]", f"{C}/o[B]")
    b.arc(f"{C}/o[B]", f"{C}/out[B]")
    net = b.build()
    assert explain_trace(trace_of(net, [f"{C}/o[B]"])) == [
        f"1. connection {C} delivered [B]  ({C}/o[B])"
    ]
    assert explain_marking(net, net.initial) == [f"connection {C} is full"]


# -- a node's contract (SEMANTICS.md section 7) -------------------------------------------


def test_what_a_run_owes_by_its_contract_is_told() -> None:
    from petriflow.compile import compile_graph
    from petriflow.graph import Event, Graph, Node, Slot
    from petriflow.nets import fire

    class Owes(Node):
        e = Event(triggered_by="process", always=True)
        a = Event(triggered_by="process", group="g")
        b = Event(triggered_by="process", group="g")

        def process(self) -> None: ...

    class Takes(Node):
        s = Slot()

    g = Graph("contract")
    k = g.add(Owes, "k")
    for port in ("e", "a", "b"):
        g.connect(k[port], g.add(Takes, f"h_{port}").s)
    net = compile_graph(g)
    started = fire(net, net.initial, net.transition_id("k/ti"))
    told = explain_marking(net, started)
    assert "node k still owes event e in this run of process (declared always)" in told
    assert "node k has not yet chosen from group g in this run of process" in told
    assert not any(line.startswith("place k.") for line in told)
    paid = fire(net, started, net.transition_id("k.e/fire[process]"))
    chose = fire(net, paid, net.transition_id("k.g/none[process]"))
    told = explain_marking(net, chose)
    assert "node k has triggered event e in this run of process" in told
    assert "node k has chosen from group g in this run of process" in told
    steps = (net.transition_id("k/ti"), net.transition_id("k.e/fire[process]"),
             net.transition_id("k.g/none[process]"))
    lines = explain_trace(Trace(net, steps, chose))
    assert lines[2].startswith("3. k triggered no event of group g (by process)")
