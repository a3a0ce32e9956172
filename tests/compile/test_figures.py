"""The dissertation's figures, replayed on compiled nets: the markings the captions describe."""

from __future__ import annotations

from petriflow.compile import analyse_pruning, compile_graph
from petriflow.graph import Event, Graph, Input, Node, Output, Slot, node, slot
from petriflow.nets import Marking, Net
from tests.common_nodes import sink, src
from tests.compile.compile_helpers import can_fire, explore, marked, run, steps, trace_to


class Vk(Node):
    x = Input(int)
    out = Output(int)
    s = Slot()

    def process(self, x): ...


class Ev(Node):
    e = Event(triggered_by="process")

    def process(self): ...


def _deliver(conn: str) -> tuple[str, str]:
    return f"{conn}/i", f"{conn}/o"


def _notify(conn: str) -> tuple[str, str]:
    return f"{conn}/no", f"{conn}/ni"


# -- figure 3.9 --------------------------------------------------------------------------

IN, OUT = "s.out->k.x", "k.out->d.x"


def _fig39() -> Net:
    g = Graph("fig39")
    s, k, d = g.add(src, "s"), g.add(Vk, "k"), g.add(sink, "d")
    g.connect(s.out, k.x)
    g.connect(k.out, d.x)
    return compile_graph(g)


def test_figure_3_9_process_wait_for_notification_notify_upstream() -> None:
    net = _fig39()
    # (a) the enabling place has a token and the input arrived: fk can be called
    m = run(net, "s/ti", "s/to", *_deliver(IN))
    assert {"k/enabled", f"{IN}/out"} <= marked(net, m) and "k/ti" in can_fire(net, m)
    # (b) the node is processing
    m = run(net, "k/ti", start=m)
    assert "k/busy" in marked(net, m) and "k/enabled" not in marked(net, m)
    # (c) outputs are generated, k is disabled
    m = run(net, "k/to", start=m)
    assert {f"{OUT}/in", "k/sent"} <= marked(net, m) and "k/enabled" not in marked(net, m)
    assert "k/no" not in can_fire(net, m)
    assert "s/no" not in can_fire(net, m)  # the source waits for k's notification too
    # (d) down-stream processes and notifies: no is enabled
    m = run(net, *_deliver(OUT), "d/ti", "d/to", "d/no", "d/ni", *_notify(OUT), start=m)
    assert f"{OUT}/nout" in marked(net, m) and "k/no" in can_fire(net, m)
    # (e) the node is re-enabled
    m = run(net, "k/no", start=m)
    assert {"k/enabled", "k/notify"} <= marked(net, m)
    # (f) the notification is propagated up-stream
    m = run(net, "k/ni", start=m)
    assert f"{IN}/nin" in marked(net, m) and "k/notify" not in marked(net, m)
    m = run(net, *_notify(IN), "s/no", start=m)
    assert "s/ti" in can_fire(net, m)


# -- figures 3.13-3.16 -------------------------------------------------------------------

class TwoByTwo(Node):
    a = Input(int)
    b = Input(int)
    x = Output(int)
    y = Output(int)

    def process(self, a, b): ...


A, B, X, Y = "s1.out->k.a", "s2.out->k.b", "k.x->d1.x", "k.y->d2.x"


def _fig313() -> Net:
    g = Graph("fig313")
    s1, s2, k = g.add(src, "s1"), g.add(src, "s2"), g.add(TwoByTwo, "k")
    d1, d2 = g.add(sink, "d1"), g.add(sink, "d2")
    g.connect(s1.out, k.a)
    g.connect(s2.out, k.b)
    g.connect(k.x, d1.x)
    g.connect(k.y, d2.x)
    return compile_graph(g)


def test_figures_3_13_to_3_16_two_inputs_two_outputs() -> None:
    net = _fig313()
    # 3.13: one message arriving does not enable the node; both do
    m = run(net, "s1/ti", "s1/to", *_deliver(A))
    assert "k/ti" not in can_fire(net, m)
    m = run(net, "s2/ti", "s2/to", *_deliver(B), start=m)
    assert "k/ti" in can_fire(net, m)
    # 3.14: processing the inputs disables the node until a notification is received
    m = run(net, "k/ti", "k/to", start=m)
    assert {f"{X}/in", f"{Y}/in"} <= marked(net, m)
    assert "k/enabled" not in marked(net, m)
    # 3.15: the connections are notified first, then the node: only one of them is not enough
    m = run(net, *_deliver(X), "d1/ti", "d1/to", "d1/no", "d1/ni", *_notify(X), start=m)
    assert "k/no" not in can_fire(net, m)
    m = run(net, *_deliver(Y), "d2/ti", "d2/to", "d2/no", "d2/ni", *_notify(Y), start=m)
    assert {f"{X}/nout", f"{Y}/nout"} <= marked(net, m) and "k/no" in can_fire(net, m)
    # 3.16: no re-enables the node, ni re-enables both incoming connections
    m = run(net, "k/no", start=m)
    assert "k/enabled" in marked(net, m)
    m = run(net, "k/ni", *_notify(A), *_notify(B), start=m)
    assert {f"{A}/enabled", f"{B}/enabled"} <= marked(net, m)
    assert {"s1/no", "s2/no"} <= can_fire(net, m)


# -- figure 3.11 -------------------------------------------------------------------------

def test_figure_3_11_slots_are_locked_out_while_the_node_processes() -> None:
    g = Graph("fig311")
    s, k, d, e = g.add(src, "s"), g.add(Vk, "k"), g.add(sink, "d"), g.add(Ev, "e")
    g.connect(s.out, k.x)
    g.connect(k.out, d.x)
    g.connect(e.e, k.s)
    net = compile_graph(g)
    fire_slot = "k.s/fire[e.e->k.s]"
    m = run(net, "e/ti", "e.e/fire[process]", "e/to", *_deliver("e.e->k.s"),
            "s/ti", "s/to", *_deliver(IN), "k/ti")
    assert fire_slot not in can_fire(net, m)
    m = run(net, "k/to", start=m)
    assert fire_slot in can_fire(net, m)
    m = run(net, fire_slot, start=m)
    assert "k/lock" not in marked(net, m)
    m2 = run(net, *_deliver(OUT), "d/ti", "d/to", "d/no", "d/ni", *_notify(OUT), "k/no",
             "k/ni", *_notify(IN), "s/no", "s/ti", "s/to", *_deliver(IN), start=m)
    assert "k/ti" not in can_fire(net, m2)  # the slot holds the lock
    m2 = run(net, "k.s/done[e.e->k.s]", start=m2)
    assert "k/ti" in can_fire(net, m2)


# -- figure 3.17 -------------------------------------------------------------------------

class Split(Node):
    x = Input(int)
    a = Output(int, emits="maybe")
    b = Output(int)

    def process(self, x): ...


@node
def relay(x: int) -> int: ...


@node
def join(x: int, y: int) -> None: ...


def _fig317() -> Graph:
    g = Graph("fig317")
    root, s, r, j = g.add(src, "root"), g.add(Split, "s"), g.add(relay, "r"), g.add(join, "j")
    g.connect(root.out, s.x)
    g.connect(s.a, r.x)
    g.connect(r.out, j.x)
    g.connect(s.b, j.y)
    return g


def test_figure_3_17_dropping_bottom_before_a_join_deadlocks() -> None:
    g = _fig317()
    assert analyse_pruning(g)["r"].has_siblings
    reach, dead = explore(compile_graph(g, colours=True))
    assert not dead
    forced = compile_graph(g, colours=True, pruning={"r": True})
    reach, dead = explore(forced)
    assert len(dead) == 1
    trace = trace_to(forced, reach, dead[0])
    assert "r/to[⊥:pruned]" in trace
    # j waits at ti for the token the pruned node never sends
    assert {"s.b->j.y/out[B]", "j/enabled", "r.out->j.x/enabled"} <= marked(forced, dead[0])
    assert not any(p.startswith("r.out->j.x/out") for p in marked(forced, dead[0]))


# -- figure 5.3 --------------------------------------------------------------------------

def test_figure_5_3_an_event_into_a_synchronous_subgraph_waits_for_its_notification() -> None:
    g = Graph("fig53", level="hfg")
    e, r, d = g.add(Ev, "e"), g.add(relay, "r"), g.add(sink, "d")
    g.connect(e.e, r.x)
    g.connect(r.out, d.x)
    net = compile_graph(g)
    c, c2 = "e.e->r.x", "r.out->d.x"
    m = run(net, "e/ti", "e.e/fire[process]", "e/to", "e/no")
    assert "e.e/enabled" not in marked(net, m)
    assert "e/ti" not in can_fire(net, m)  # e's node waits for its event to be notified
    m = run(net, *_deliver(c), "r/ti", "r/to", start=m)
    assert "e.e/notified" not in can_fire(net, m)  # the sub-graph has not notified yet
    m = run(net, *_deliver(c2), "d/ti", "d/to", "d/no", "d/ni", *_notify(c2), "r/no",
            "r/ni", *_notify(c), start=m)
    m = run(net, "e.e/notified", start=m)
    assert "e/ti" in can_fire(net, m)


# -- figure 5.4 --------------------------------------------------------------------------

def test_figure_5_4_an_output_into_a_slot_notifies_at_once() -> None:
    class Async(Node):
        @slot
        def inp(self, x: int) -> None: ...

    g = Graph("fig54", level="hfg")
    s1, s2, h = g.add(src, "s1"), g.add(src, "s2"), g.add(Async, "h")
    g.connect(s1.out, h.inp)
    g.connect(s2.out, h.inp)
    net = compile_graph(g)
    c = "s1.out->h.inp"
    m = run(net, "s1/ti", "s1/to", *_deliver(c), f"h.inp/fire[{c}]", f"h.inp/done[{c}]",
            *_notify(c), "s1/no")
    assert "s1/ti" in can_fire(net, m)  # no waiting for anything down-stream of the slot
    reach, dead = explore(net)
    assert not dead and all(x.is_safe() for x in reach)


# -- figure 5.5 --------------------------------------------------------------------------

class Handler(Node):
    s = Slot()
    ev = Event(triggered_by="s")


def test_figure_5_5_a_subgraph_relays_like_a_node() -> None:
    inner = Graph("inner", level="hfg")
    x, y, se = inner.add_input("x", int), inner.add_output("y", int), inner.add_slot("s")
    n, h = inner.add(relay, "n"), inner.add(Handler, "h")
    inner.connect(x, n.x)
    inner.connect(n.out, y)
    inner.connect(se, h.s)
    g = Graph("fig55", level="hfg")
    s, v, d, e = g.add(src, "s"), g.add(inner, "v"), g.add(sink, "d"), g.add(Ev, "e")
    g.connect(s.out, v.x)
    g.connect(v.y, d.x)
    g.connect(e.e, v.s)
    net = compile_graph(g)
    cin, dx, dy, cout = "s.out->v.x", "v:*x->v:n.x", "v:n.out->v:*y", "v.y->d.x"
    m = run(net, "s/ti", "s/to", *_deliver(cin), "v/ti", *_deliver(dx), "v:n/ti", "v:n/to",
            *_deliver(dy), "v/to", *_deliver(cout), "d/ti", "d/to", "d/no", "d/ni",
            *_notify(cout), "v/no", *_notify(dy), "v:n/no", "v:n/ni", *_notify(dx), "v/ni")
    assert {f"{cin}/nin", "v/enabled"} <= marked(net, m)
    # the slot relays to the inner *E and notifies outside only after the inside notified
    ce, de = "e.e->v.s", "v:*s->v:h.s"
    m = run(net, "e/ti", "e.e/fire[process]", "e/to", *_deliver(ce), f"v.s/fire[{ce}]",
            start=m)
    assert f"v.s/done[{ce}]" not in can_fire(net, m)
    m = run(net, *_deliver(de), f"v:h.s/fire[{de}]", f"v:h.s/done[{de}]", *_notify(de),
            f"v.s/done[{ce}]", start=m)
    assert f"{ce}/nin" in marked(net, m)
    reach, dead = explore(net, limit=200_000)
    assert not dead and all(x.is_safe() for x in reach)


# -- figure 7.3 --------------------------------------------------------------------------

class StateNode(Node):
    activity = "state"

    def process(self): ...


class V1(StateNode):
    s0 = Slot()
    e2 = Event(triggered_by="process")
    e3 = Event(triggered_by="process")


class V2(StateNode):
    s2 = Slot()
    e4 = Event(triggered_by="process")


class Vq(StateNode):
    s3 = Slot()
    s4 = Slot()


def _fig73() -> Net:
    g = Graph("fig73", level="afg")
    init, v1, v2, vq = g.add_init("E1"), g.add(V1, "v1"), g.add(V2, "v2"), g.add(Vq, "vq")
    g.connect(init, v1.s0, active=True)
    g.connect(v1.e2, v2.s2, active=True)
    g.connect(v1.e3, vq.s3, active=True)
    g.connect(v2.e4, vq.s4, active=True)
    return compile_graph(g, colours=True)


def _activity_tokens(net: Net, m: Marking) -> list[str]:
    on = marked(net, m)
    return sorted(p for p in on if p.endswith("/active") or p.endswith("+]")
                  or p == "*E1/enabled")


def test_figure_7_3_an_fsm_as_an_afg_keeps_one_activity_token() -> None:
    net = _fig73()
    reach, dead = explore(net)
    assert not dead
    active_nodes = set()
    for m in reach:
        tokens = _activity_tokens(net, m)
        assert len(tokens) == 1, tokens  # one state is current, or its activation in transit
        active_nodes |= {t.split("/")[0] for t in tokens if t.endswith("/active")}
    assert active_nodes == {"v1", "v2", "vq"}
    m = steps(net, "*E1/fire", "*E1->v1.s0/i", "*E1->v1.s0/o", "v1.s0/fire[*E1->v1.s0]")
    assert "v1/active" in marked(net, m)
    m = steps(net, "v1.s0/done[*E1->v1.s0]", "v1/ti", "v1.e2/fire[process]", start=m)
    assert {"v1/inactive", "v1.e2->v2.s2/in[E+]"} <= marked(net, m)
    assert not any(t.name.startswith("v1.e3/fire") for t in net.transitions
                   if t.name in can_fire(net, m))  # the other transition is now excluded


# -- figure 7.4 --------------------------------------------------------------------------

class Buffer(Node):
    @slot
    def inp(self, x: int) -> None: ...

    @slot
    def wake(self, x: object) -> None: ...

    b2 = Event(triggered_by="inp")


class Sq(Node):
    @slot
    def go(self, x: object) -> None: ...


class Trigger(Node):
    e0 = Event(triggered_by="process")

    def process(self): ...


def test_figure_7_4_the_buffer_hands_activity_on_with_the_next_message() -> None:
    g = Graph("fig74", level="afg")
    vk, vb, sq = g.add(src, "vk"), g.add(Buffer, "vb"), g.add(Sq, "sq")
    trig = g.add(Trigger, "trig", active=True)
    g.connect(vk.out, vb.inp)
    g.connect(trig.e0, vb.wake, active=True)
    g.connect(vb.b2, sq.go, active=True)
    net = compile_graph(g, colours=True)
    b1, e0, b2 = "vk.out->vb.inp", "trig.e0->vb.wake", "vb.b2->sq.go"
    relay_b1 = ("vk/ti", "vk/to", f"{b1}/i", f"{b1}/o", f"vb.inp/fire[{b1}]",
                f"vb.b2/fire[inp[{b1}]]", f"vb.inp/done[{b1}]", f"{b1}/no", f"{b1}/ni",
                "vk/no")
    # while vb is inactive, B2 carries modifier 0 and sq stays inactive
    m = steps(net, *relay_b1)
    assert f"{b2}/in[E]" in marked(net, m)
    m = steps(net, f"{b2}/i", f"{b2}/o", f"sq.go/fire[{b2}]", f"sq.go/done[{b2}]",
              f"{b2}/no", f"{b2}/ni", "vb.b2/notified", start=m)
    assert {"sq/inactive", "vb/inactive"} <= marked(net, m)
    # E0 (+1) activates vb ...
    m = steps(net, "trig/ti", "trig.e0/fire[process]", "trig/to", f"{e0}/i", f"{e0}/o",
              f"vb.wake/fire[{e0}]", start=m)
    assert {"vb/active", "trig/inactive"} <= marked(net, m)
    m = steps(net, f"vb.wake/done[{e0}]", start=m)
    # ... and the next relayed B2 carries +1: vb turns inactive, sq active
    m = steps(net, *relay_b1, start=m)
    assert {f"{b2}/in[E+]", "vb/inactive"} <= marked(net, m)
    m = steps(net, f"{b2}/i", f"{b2}/o", f"sq.go/fire[{b2}]", start=m)
    assert "sq/active" in marked(net, m)
