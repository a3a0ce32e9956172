"""Graph -> Petri net, exactly as SEMANTICS.md sections 1-4, 6, 8, 9 and 11 say.

The flow level (``colours=False``) is the plain net of sections 2-4: tokens carry nothing.
The colour level (``colours=True``) unfolds the places that carry data into colour variants
(``c/buf[B]``, ``c/buf[⊥]``, and at level ``afg`` ``c/buf[B+]``, ``c/buf[B-]``) and every
transition into one variant per colour binding, each variant carrying ``logical`` (the
logical name) and ``colour`` (the binding).  Both levels come from one code path: at the
flow level every colour set is the single "colour" ``None``.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from petriflow.compile._flat import FlatConn, FlatGraph, FlatNode, Side, flatten, fsm_port
from petriflow.compile._pruning import pruning_of
from petriflow.errors import CompileError, GraphError
from petriflow.graph import Event, Graph, Input, Output
from petriflow.graph._graph import LEVELS, Level
from petriflow.nets import Net, NetBuilder, Place, Transition
from petriflow.nets.origin import arg_of

__all__ = ["compile_graph"]

BOTTOM = "⊥"
Colour = str | None


def _name(logical: str, colour: Colour) -> str:
    return logical if colour is None else f"{logical}[{colour}]"


@dataclass(slots=True)
class _Run:
    """What a node's contract adds to one handler run (section 7): places its start
    produces, places its end (``to``/``done``) consumes, and per event the extra places
    its ``fire[h]`` consumes and produces."""

    start: list[str] = field(default_factory=list)
    end: list[str] = field(default_factory=list)
    fire: dict[str, tuple[list[str], list[str]]] = field(default_factory=dict)


@dataclass(slots=True)
class _Acc:
    """Places and transitions as they are found; fed to :class:`NetBuilder` at the end."""

    places: dict[str, tuple[Place, int]] = field(default_factory=dict)
    trans: dict[str, tuple[Transition, list[str], list[str], list[str]]] = \
        field(default_factory=dict)

    def place(self, logical: str, role: str, element: str, colour: Colour = None,
              tokens: int = 0) -> str:
        name = _name(logical, colour)
        if name not in self.places:
            self.places[name] = (Place(name, role, element, None if colour is None
                                       else logical, colour, arg_of(logical, element)), tokens)
        return name

    def transition(self, logical: str, role: str, element: str, colour: Colour,
                   pre: Iterable[str], post: Iterable[str], read: Iterable[str] = ()) -> None:
        name = _name(logical, colour)
        if name in self.trans:
            raise AssertionError(f"transition {name!r} compiled twice")
        self.trans[name] = (Transition(name, role, element,
                                       None if colour is None else logical, colour,
                                       arg_of(logical, element)),
                            list(pre), list(post), list(read))

    def build(self, name: str) -> Net:
        b = NetBuilder(name)
        for p, (place, tokens) in self.places.items():
            b.place(p, tokens=tokens, role=place.role, element=place.element,
                    logical=place.logical, colour=place.colour, arg=place.arg)
        for t, (tr, _, _, _) in self.trans.items():
            b.transition(t, role=tr.role, element=tr.element, logical=tr.logical,
                         colour=tr.colour, arg=tr.arg)
        for t, (_, pre, post, read) in self.trans.items():
            for p in pre:
                b.arc(p, t)
            for p in post:
                b.arc(t, p)
            for p in read:
                b.read_arc(p, t)
        return b.build()


def _modifier(colour: Colour) -> str:
    return colour[-1] if colour is not None and colour[-1] in "+-" else ""


class _Compiler:
    def __init__(self, flat: FlatGraph, colours: bool, activity: bool,
                 prune: Mapping[str, bool]) -> None:
        self.flat = flat
        self.colours = colours
        self.activity = activity
        self.prune = prune
        self.acc = _Acc()
        self.cols: dict[str, tuple[Colour, ...]] = {}
        self.busy: dict[str, set[Colour]] = {}
        #: node -> handler key -> what its contract adds to the run (section 7)
        self.runs: dict[str, dict[str, _Run]] = {}

    # -- colours -----------------------------------------------------------------------

    def _message(self, conn: FlatConn, active: Colour | bool, forwarded: str | None = None,
                 ) -> Colour:
        """The colour of a message on ``conn`` sent by a node whose activity is ``active``;
        ``forwarded`` is the modifier (``""``, ``"+"``, ``"-"``) a forwarding node passes
        on instead."""
        if not self.colours:
            return None
        base = "B" if conn.src_kind == "output" else "E"
        if not (self.activity and conn.active):
            return base
        src = self.flat.nodes[conn.src.owner]
        port = src.spec.port(conn.src.port)
        if port is not None and getattr(port, "deactivates", False):
            return base + "-"
        if forwarded is not None:
            return base + forwarded
        return base + ("+" if active in ("active", True) else "")

    def _forwards(self, node: FlatNode) -> bool:
        return self.colours and self.activity and node.spec.forwards_activity

    def _may_skip(self, node: FlatNode) -> bool:
        if node.spec.essential:
            return False
        return any(BOTTOM in self.cols.get(c.id, ()) for p in node.spec.inputs if not p.optional
                   for c in self.flat.into(node.id, p.name, _side(node)))

    def _colour_sets(self) -> None:
        """Which colours each connection may carry: a fixpoint, since ``⊥`` propagates."""
        for c in self.flat.conns:
            self.cols[c.id] = ()
        changed = True
        while changed:
            changed = False
            for c in self.flat.conns:
                grown = self._possible(c) | set(self.cols[c.id])
                if grown != set(self.cols[c.id]):
                    self.cols[c.id] = tuple(sorted(grown, key=_colour_order))
                    changed = True
        for c in self.flat.conns:
            # a connection nothing can feed still gets its places (its transitions are dead)
            if not self.cols[c.id]:
                self.cols[c.id] = ("B" if c.src_kind == "output" else "E",)

    def _possible(self, c: FlatConn) -> set[Colour]:
        if not self.colours:
            return {None}
        src = self.flat.nodes[c.src.owner]
        if src.kind == "relay":
            return self._relayed(c)
        out: set[Colour] = set()
        if src.kind == "env" and src.env is not None and src.env.init:
            return {self._message(c, True)}
        forwards = self._forwards(src) and self.activity and c.active
        if c.src_kind == "event":
            out.add(self._message(c, False))
            if self.activity and c.active:
                out.add(self._message(c, True))
            if forwards:
                out.add(self._message(c, False, "-"))
            return out
        port = src.spec.port(c.src.port)
        emits = getattr(port, "emits", "always")
        if emits != "never":
            out.add(self._message(c, False))
            if self.activity and c.active:
                out.add(self._message(c, True))
            if forwards:
                out.add(self._message(c, False, "-"))
        if emits != "always" or self._may_skip(src) or src.spec.activity == "gate":
            out.add(BOTTOM)
        return out

    def _acts(self, node: FlatNode, relevant: bool) -> tuple[Colour, ...]:
        if self.colours and self.activity and node.kind == "node" and relevant:
            return ("active", "inactive")
        return (None,)

    def _act_arcs(self, k: str, before: Colour, after: Colour,
                  pre: list[str], post: list[str]) -> None:
        if before is None:
            return
        if after is None:
            raise AssertionError(f"node {k!r} lost its activity state")
        pre.append(self.acc.place(f"{k}/{before}", before, k))
        post.append(self.acc.place(f"{k}/{after}", after, k))

    # -- connections -------------------------------------------------------------------

    def connection(self, c: FlatConn) -> None:
        a, e = self.acc, c.id
        for col in self.cols[e]:
            a.place(f"{e}/in", "in", e, col)
        a.place(f"{e}/enabled", "enabled", e, tokens=1)
        for col in self.cols[e]:
            a.place(f"{e}/buf", "buf", e, col)
        for col in self.cols[e]:
            a.place(f"{e}/out", "out", e, col)
        for role in ("nin", "nback", "nout"):
            a.place(f"{e}/{role}", role, e)
        for col in self.cols[e]:
            a.transition(f"{e}/i", "i", e, col, [_name(f"{e}/in", col), f"{e}/enabled"],
                         [_name(f"{e}/buf", col)])
        for col in self.cols[e]:
            a.transition(f"{e}/o", "o", e, col, [_name(f"{e}/buf", col)],
                         [_name(f"{e}/out", col)])
        a.transition(f"{e}/no", "no", e, None, [f"{e}/nin"], [f"{e}/nback"])
        a.transition(f"{e}/ni", "ni", e, None, [f"{e}/nback"], [f"{e}/enabled", f"{e}/nout"])

    # -- nodes -------------------------------------------------------------------------

    def node(self, n: FlatNode) -> None:
        k, spec, a, side = n.id, n.spec, self.acc, _side(n)
        inputs = [(p, c) for p in spec.inputs for c in self.flat.into(k, p.name, side)]
        outputs = [(p, self.flat.out_of(k, p.name, side)) for p in spec.outputs]
        outputs = [(p, cs) for p, cs in outputs if cs]
        out_conns = [c for _, cs in outputs for c in cs]
        events = [(e, self.flat.out_of(k, e.name, side)) for e in spec.events]
        events = [(e, cs) for e, cs in events if cs]
        if self.activity and self.colours and n.kind == "node":
            a.place(f"{k}/active", "active", k, tokens=int(n.active))
            a.place(f"{k}/inactive", "inactive", k, tokens=int(not n.active))
        has_lock = spec.has_process or any(self.flat.into(k, s.name, side) for s in spec.slots)
        if has_lock:
            a.place(f"{k}/lock", "lock", k, tokens=1)
        for e, _ in events:
            a.place(f"{k}.{e.name}/enabled", "enabled", f"{k}.{e.name}", tokens=1)
            a.place(f"{k}.{e.name}/sent", "sent", f"{k}.{e.name}")
        self.runs[k] = self._contract(n, [e for e, _ in events])
        if spec.has_process:
            self._process(n, inputs, outputs, out_conns, [e for e, _ in events])
        for s in spec.slots:
            for c in self.flat.into(k, s.name, side):
                self._slot(n, s.name, c)
        for e, conns in events:
            self._event(n, e, conns)

    def _handlers(self, n: FlatNode, e: Event) -> list[tuple[str, str | None]]:
        """``(handler key, slot connection id)`` of every handler run that may trigger
        ``e``: ``process``, or ``s[c]`` for slot ``s`` serving connection ``c``."""
        spec, found = n.spec, list[tuple[str, str | None]]()
        for h in spec.triggers(e):
            if h == "process" and spec.has_process:
                found.append(("process", None))
            elif h != "process":
                found += [(f"{h}[{c.id}]", c.id) for c in self.flat.into(n.id, h, _side(n))]
        return found

    def _contract(self, n: FlatNode, events: Sequence[Event]) -> dict[str, _Run]:
        """What ``always`` events and exclusive groups add to each handler run.

        An ``always`` event ``e`` owes ``k.e/due[h]`` from the start of run ``h`` until
        ``k.e/fire[h]`` turns it into ``k.e/paid[h]``, which the run's end consumes.  A
        group ``g`` is ``k.g/open[h]`` from the start; a member's ``fire[h]`` or the choice
        ``k.g/none[h]`` (trigger no member) closes it, and the end consumes
        ``k.g/closed[h]``: at most one member per run, decided by the node.
        """
        k, a = n.id, self.acc
        runs: dict[str, _Run] = {}
        for e in events:
            for h, _ in self._handlers(n, e):
                run = runs.setdefault(h, _Run())
                if e.always:
                    el = f"{k}.{e.name}"
                    due = a.place(f"{el}/due[{h}]", "due", el)
                    paid = a.place(f"{el}/paid[{h}]", "paid", el)
                    run.start.append(due)
                    run.end.append(paid)
                    run.fire[e.name] = ([due], [paid])
                elif e.group is not None:
                    el = f"{k}.{e.group}"
                    opened = a.place(f"{el}/open[{h}]", "open", el)
                    closed = a.place(f"{el}/closed[{h}]", "closed", el)
                    if opened not in run.start:
                        run.start.append(opened)
                        run.end.append(closed)
                        a.transition(f"{el}/none[{h}]", "none", el, None, [opened], [closed])
                    run.fire[e.name] = ([opened], [closed])
        return runs

    def _run(self, k: str, h: str) -> _Run:
        return self.runs.get(k, {}).get(h) or _Run()

    def _process(self, n: FlatNode, inputs: Sequence[tuple[Input, FlatConn]],
                 outputs: Sequence[tuple[Output, list[FlatConn]]], out_conns: list[FlatConn],
                 events: Sequence[Event]) -> None:
        k, spec, a = n.id, n.spec, self.acc
        # a pipelined input is notified by ``ti`` (section 11); with no other input left,
        # ``k/ni`` would notify nothing, so the node is enabled again by ``k/no`` alone,
        # as a source is
        taken = [f"{c.id}/nin" for _, c in inputs if c.pipelined]
        waiting = [f"{c.id}/nin" for _, c in inputs if not c.pipelined]
        source = not waiting
        a.place(f"{k}/enabled", "enabled", k, tokens=1)
        a.place(f"{k}/sent", "sent", k)
        if not source:
            a.place(f"{k}/notify", "notify", k)
        reads = [f"{k}.{e.name}/enabled" for e in events]
        busy: set[Colour] = set()
        in_active = any(c.active for _, c in inputs)
        for binding in itertools.product(*(self.cols[c.id] for _, c in inputs)):
            for act in self._acts(n, in_active):
                run = spec.essential or not any(
                    col == BOTTOM and not p.optional
                    for (p, _), col in zip(inputs, binding, strict=True))
                mods = {_modifier(col) for col in binding}
                after = act
                if act == "inactive" and "+" in mods:
                    after = "active"
                elif act == "active" and "-" in mods:
                    after = "inactive"
                b = None if not self.colours else ("B" if run else BOTTOM)
                if b == "B" and self._forwards(n):
                    # the run remembers what it received, to pass it on (section 6.1)
                    b += "+" if "+" in mods else "-" if "-" in mods else ""
                busy.add(b)
                pre = [_name(f"{c.id}/out", col) for (_, c), col in zip(inputs, binding,
                                                                          strict=True)]
                pre += [f"{k}/enabled", f"{k}/lock"]
                post = [a.place(f"{k}/busy", "busy", k, b), *taken]
                if b != BOTTOM:
                    post += self._run(k, "process").start
                self._act_arcs(k, act, after, pre, post)
                label = _label([*binding], act)
                a.transition(f"{k}/ti", "ti", k, label, pre, post, reads)
        self.busy[k] = busy
        out_active = any(c.active for c in out_conns) or spec.activity == "gate"
        for b in sorted(busy, key=_colour_order):
            if b == BOTTOM:
                self._skip(n, out_conns)
                continue
            for act in self._acts(n, out_active):
                choices: list[tuple[Colour, ...]] = []
                for p, _ in outputs:
                    if not self.colours:
                        choices.append((None,))
                    elif spec.activity == "gate" and act == "inactive":
                        choices.append((BOTTOM,))
                    else:
                        choices.append({"always": ("B",), "maybe": ("B", BOTTOM),
                                        "never": (BOTTOM,)}[p.emits])
                forwarded = _modifier(b) if self._forwards(n) else None
                for choice in itertools.product(*choices):
                    post, emitted = [f"{k}/lock", f"{k}/sent"], set()
                    for (_, conns), pick in zip(outputs, choice, strict=True):
                        for c in conns:
                            col = BOTTOM if pick == BOTTOM else self._message(c, act,
                                                                              forwarded)
                            emitted.add(_modifier(col))
                            post.append(_name(f"{c.id}/in", col))
                    after = "inactive" if "+" in emitted else act
                    pre = [_name(f"{k}/busy", b), *self._run(k, "process").end]
                    self._act_arcs(k, act, after, pre, post)
                    shown = f"{b}:{','.join(map(str, choice))}" if choice else b
                    label = None if b is None else _label([shown], act)
                    a.transition(f"{k}/to", "to", k, label, pre, post)
        pre = [f"{k}/sent"] + [f"{c.id}/nout" for c in out_conns]
        a.transition(f"{k}/no", "no", k, None, pre,
                     [f"{k}/enabled"] + ([] if source else [f"{k}/notify"]))
        if not source:
            a.transition(f"{k}/ni", "ni", k, None, [f"{k}/notify"], waiting)

    def _skip(self, n: FlatNode, out_conns: list[FlatConn]) -> None:
        """``to`` after a ``⊥``: forward ``⊥`` everywhere, or (pruned) drop it."""
        k, a = n.id, self.acc
        pre = [_name(f"{k}/busy", BOTTOM)]
        if self.prune.get(k, False):
            post = [f"{k}/lock", f"{k}/sent"] + [f"{c.id}/nout" for c in out_conns]
            a.transition(f"{k}/to", "to", k, "⊥:pruned", pre, post)
            return
        post = [f"{k}/lock", f"{k}/sent"] + [_name(f"{c.id}/in", BOTTOM) for c in out_conns]
        a.transition(f"{k}/to", "to", k, BOTTOM, pre, post)

    def _slot(self, n: FlatNode, s: str, c: FlatConn) -> None:
        k, a, el = n.id, self.acc, f"{n.id}.{s}"
        busy = a.place(f"{el}/busy[{c.id}]", "busy", el)
        for col in self.cols[c.id]:
            out = _name(f"{c.id}/out", col)
            if col == BOTTOM:
                a.transition(f"{el}/fire[{c.id}]", "fire", el, col, [out], [f"{c.id}/nin"])
                continue
            for act in self._acts(n, c.active):
                after = act
                if act == "inactive" and _modifier(col) == "+":
                    after = "active"
                elif act == "active" and _modifier(col) == "-":
                    after = "inactive"
                run = self._run(k, f"{s}[{c.id}]")
                pre, post = [out, f"{k}/lock"], [busy, *run.start]
                self._act_arcs(k, act, after, pre, post)
                a.transition(f"{el}/fire[{c.id}]", "fire", el, _label([col], act), pre, post)
        a.transition(f"{el}/done[{c.id}]", "done", el, None,
                     [busy, *self._run(k, f"{s}[{c.id}]").end], [f"{k}/lock", f"{c.id}/nin"])

    def _event(self, n: FlatNode, e: Event, conns: list[FlatConn]) -> None:
        k, spec, a = n.id, n.spec, self.acc
        el = f"{k}.{e.name}"
        # (handler key, its busy place, the modifier a forwarding run passes on, label part)
        handlers: list[tuple[str, str, str | None, Colour]] = []
        for h, conn in self._handlers(n, e):
            if conn is not None:
                handlers.append((h, f"{k}.{h.partition('[')[0]}/busy[{conn}]", None, None))
            elif not self.colours:
                handlers.append((h, f"{k}/busy", None, None))
            elif self._forwards(n):
                handlers += [(h, _name(f"{k}/busy", b), _modifier(b), b)
                             for b in sorted(self.busy.get(k, ()), key=_colour_order)
                             if b != BOTTOM]
            elif "B" in self.busy.get(k, set()):
                handlers.append((h, _name(f"{k}/busy", "B"), None, None))
        relevant = any(c.active for c in conns) or spec.activity == "state"
        for h, busy, forwarded, shown in handlers:
            extra_pre, extra_post = self._run(k, h).fire.get(e.name, ([], []))
            for act in self._acts(n, relevant):
                if spec.activity == "state" and act == "inactive":
                    continue
                post, emitted = [f"{el}/sent", *extra_post], set()
                for c in conns:
                    col = self._message(c, act, forwarded)
                    emitted.add(_modifier(col))
                    post.append(_name(f"{c.id}/in", col))
                after = "inactive" if "+" in emitted else act
                pre = [f"{el}/enabled", *extra_pre]
                self._act_arcs(k, act, after, pre, post)
                label = _label([] if shown is None else [shown], act)
                a.transition(f"{el}/fire[{h}]", "fire", el, label, pre, post, [busy])
        a.transition(f"{el}/notified", "notified", el, None,
                     [f"{el}/sent"] + [f"{c.id}/nout" for c in conns], [f"{el}/enabled"])

    def env_event(self, n: FlatNode) -> None:
        """A top-level ``*E``: the environment may send an event whenever it was notified."""
        k, a = n.id, self.acc
        port = n.env
        if port is None:
            raise AssertionError("environment node without its graph port")
        conns = self.flat.out_of(k, port.name, "env")
        a.place(f"{k}/enabled", "enabled", k, tokens=1)
        a.place(f"{k}/sent", "sent", k)
        post = [f"{k}/sent"] + [_name(f"{c.id}/in", self.cols[c.id][0]) for c in conns]
        a.transition(f"{k}/fire", "fire", k, None, [f"{k}/enabled"], post)
        back = [] if port.init else [f"{k}/enabled"]
        a.transition(f"{k}/notified", "notified", k, None,
                     [f"{k}/sent"] + [f"{c.id}/nout" for c in conns], back)

    # -- sub-graphs --------------------------------------------------------------------

    def _carry(self, colour: Colour, onto: FlatConn) -> Colour:
        """What a relay hands on: the same message (its modifier only onto an active
        connection, as every inactive connection carries 0), ``⊥`` as ``⊥``."""
        if colour is None or colour == BOTTOM:
            return colour
        base = "B" if onto.src_kind == "output" else "E"
        keep = self.activity and onto.active
        return base + (_modifier(colour) if keep else "")

    def _relayed(self, c: FlatConn) -> set[Colour]:
        """The colours a relay may put on ``c``, one of its onward connections."""
        k, port, f = c.src.owner, c.src.port, self.flat
        sources = f.into(k, port, "inner" if c.src.side == "outer" else "outer")
        found = {self._carry(x, c) for d in sources for x in self.cols[d.id]}
        if self.flat.nodes[k].iterate and c.src_kind == "output":
            # inside: one element of the list; outside: the gathered list (maybe empty)
            return {self._carry("B", c)}
        if c.src_kind == "event":
            found.discard(BOTTOM)  # a slot takes ⊥ and notifies; it relays no ⊥ event
        elif not sources:
            found.add(BOTTOM)  # nothing feeds this port: it carries no message
        return found

    def relay(self, n: FlatNode) -> None:
        k, spec, a, f = n.id, n.spec, self.acc, self.flat
        outer_in = [(p.name, f.into(k, p.name, "outer")) for p in spec.inputs]
        outer_out = [c for p in spec.outputs for c in f.out_of(k, p.name, "outer")]
        inner_o = [d for p in spec.inputs for d in f.out_of(k, p.name, "inner")]
        inner_i = [(p.name, f.into(k, p.name, "inner")) for p in spec.outputs]
        if spec.has_process:
            source = not spec.inputs
            a.place(f"{k}/enabled", "enabled", k, tokens=1)
            a.place(f"{k}/running", "running", k)
            a.place(f"{k}/sent", "sent", k)
            if not source:
                a.place(f"{k}/notify", "notify", k)
            self._relay_ti(n, outer_in)
            if n.iterate:
                a.place(f"{k}/element", "element", k)
                a.place(f"{k}/gathered", "gathered", k)
                # an element of the list is a message; the inner graph may answer it with
                # any colour its connections carry, one ``gather`` variant per binding
                element = "B" if self.colours else None
                a.transition(f"{k}/next", "next", k, None, [f"{k}/running"],
                             [f"{k}/element"] + [_name(f"{d.id}/in", self._carry(element, d))
                                                 for d in inner_o])
                gathered = [d for _, ds in inner_i for d in ds]
                for binding in itertools.product(*(self.cols[d.id] for d in gathered)):
                    a.transition(f"{k}/gather", "gather", k, _label([*binding], None),
                                 [f"{k}/element"] + [_name(f"{d.id}/out", col) for d, col
                                                     in zip(gathered, binding, strict=True)],
                                 [f"{k}/gathered"] + [f"{d.id}/nin" for d in gathered])
                a.transition(f"{k}/resume", "resume", k, None,
                             [f"{k}/gathered"] + [f"{d.id}/nout" for d in inner_o],
                             [f"{k}/running"])
            self._relay_to(n, inner_i)
            # a pipelined inner connection into ``*I`` was notified by ``v/to`` already
            nins = [] if n.iterate else [f"{d.id}/nin" for _, ds in inner_i for d in ds
                                         if not d.pipelined]
            a.transition(f"{k}/no", "no", k, None,
                         [f"{k}/sent"] + [f"{c.id}/nout" for c in outer_out],
                         [*nins, f"{k}/enabled" if source else f"{k}/notify"])
            if not source:
                nouts = [] if n.iterate else [f"{d.id}/nout" for d in inner_o]
                a.transition(f"{k}/ni", "ni", k, None, [f"{k}/notify", *nouts],
                             [f"{k}/enabled"] + [f"{c.id}/nin" for _, cs in outer_in
                                                 for c in cs if not c.pipelined])
        for s in spec.slots:
            self._relay_pair(k, s.name, f.into(k, s.name, "outer"), f.out_of(k, s.name, "inner"))
        for e in spec.events:
            self._relay_pair(k, e.name, f.into(k, e.name, "inner"), f.out_of(k, e.name, "outer"))

    def _relay_ti(self, n: FlatNode, outer_in: list[tuple[str, list[FlatConn]]]) -> None:
        k, a = n.id, self.acc
        conns = [c for _, cs in outer_in for c in cs]
        for binding in itertools.product(*(self.cols[c.id] for c in conns)):
            got = {c.dst.port: col for c, col in zip(conns, binding, strict=True)}
            # a pipelined outer input is notified as the sub-graph takes it (section 11)
            post = [f"{k}/running"] + [f"{c.id}/nin" for c in conns if c.pipelined]
            if not n.iterate:
                for port, _ in outer_in:
                    for d in self.flat.out_of(k, port, "inner"):
                        col = got.get(port, BOTTOM if self.colours else None)
                        post.append(_name(f"{d.id}/in", self._carry(col, d)))
            pre = [_name(f"{c.id}/out", col) for c, col in zip(conns, binding, strict=True)]
            a.transition(f"{k}/ti", "ti", k, _label([*binding], None), [*pre, f"{k}/enabled"],
                         post)

    def _relay_to(self, n: FlatNode, inner_i: list[tuple[str, list[FlatConn]]]) -> None:
        k, a = n.id, self.acc
        inner = [] if n.iterate else [d for _, ds in inner_i for d in ds]
        for binding in itertools.product(*(self.cols[d.id] for d in inner)):
            got = {d.dst.port: col for d, col in zip(inner, binding, strict=True)}
            post = [f"{k}/sent"]
            for port, _ in inner_i:
                for c in self.flat.out_of(k, port, "outer"):
                    # an iterating relay always sends the gathered list (maybe empty)
                    fallback = None if not self.colours else "B" if n.iterate else BOTTOM
                    col = got.get(port, fallback)
                    post.append(_name(f"{c.id}/in", self._carry(col, c)))
            pre = [_name(f"{d.id}/out", col) for d, col in zip(inner, binding, strict=True)]
            post += [f"{d.id}/nin" for d in inner if d.pipelined]
            a.transition(f"{k}/to", "to", k, _label([*binding], None), [f"{k}/running", *pre],
                         post)

    def _relay_pair(self, k: str, port: str, into: list[FlatConn],
                    onward: list[FlatConn]) -> None:
        """Relay each token of ``into`` to every ``onward`` connection; notify only after
        all of them have notified, so no queue builds up (figure 5.5)."""
        a, el = self.acc, f"{k}.{port}"
        if not into:
            return
        a.place(f"{el}/enabled", "enabled", el, tokens=1)
        for c in into:
            busy = a.place(f"{el}/busy[{c.id}]", "busy", el)
            for col in self.cols[c.id]:
                out = _name(f"{c.id}/out", col)
                if col == BOTTOM:
                    a.transition(f"{el}/fire[{c.id}]", "fire", el, col, [out], [f"{c.id}/nin"])
                    continue
                a.transition(f"{el}/fire[{c.id}]", "fire", el, col, [out, f"{el}/enabled"],
                             [busy] + [_name(f"{d.id}/in", self._carry(col, d)) for d in onward])
            a.transition(f"{el}/done[{c.id}]", "done", el, None,
                         [busy] + [f"{d.id}/nout" for d in onward],
                         [f"{c.id}/nin", f"{el}/enabled"])

    # -- FSMs --------------------------------------------------------------------------

    def fsm(self, n: FlatNode) -> None:
        machine, k, a, f = n.fsm, n.id, self.acc, self.flat
        if machine is None:
            raise AssertionError("FSM node without its machine")
        for s in machine.states:
            a.place(f"{k}/state[{s}]", "final" if s in machine.final else "state", k,
                    tokens=int(s == machine.initial and not machine.entry[s]))
        emits = {fsm_port(r): f.out_of(k, fsm_port(r), "fsm") for r in machine.emits()}
        for port in emits:
            a.place(f"{k}.{port}/enabled", "enabled", f"{k}.{port}", tokens=1)
            a.place(f"{k}.{port}/sent", "sent", f"{k}.{port}")

        def entry(state: str) -> tuple[list[str], list[str]]:
            pre, post = [], []
            for ref in machine.entry[state]:
                port = fsm_port(ref)
                pre.append(f"{k}.{port}/enabled")
                post.append(f"{k}.{port}/sent")
                post += [_name(f"{c.id}/in", self.cols[c.id][0]) for c in emits[port]]
            return pre, post

        if machine.entry[machine.initial]:
            a.place(f"{k}/start", "start", k, tokens=1)
            pre, post = entry(machine.initial)
            a.transition(f"{k}/enter[{machine.initial}]", "enter", k, None,
                         [f"{k}/start", *pre], [f"{k}/state[{machine.initial}]", *post])
        triggers = {r.label: f.into(k, fsm_port(r), "fsm")[0] for r in machine.triggers()}
        for t in machine.transitions:
            pre, post = entry(t.dst)
            pre.insert(0, f"{k}/state[{t.src}]")
            post.insert(0, f"{k}/state[{t.dst}]")
            cols: tuple[Colour, ...] = (None,)
            c = None if t.on is None else triggers[t.on.label]
            if c is not None:
                cols = self.cols[c.id]
            for col in cols:
                extra_pre = [] if c is None else [_name(f"{c.id}/out", col)]
                extra_post = [] if c is None else [f"{c.id}/nin"]
                a.transition(f"{k}/delta[{t.name}]", "delta", k, col, pre + extra_pre,
                             post + extra_post)
        for s in machine.states:
            waits = {t.on.label for t in machine.transitions if t.src == s and t.on is not None}
            for label, c in triggers.items():
                if label in waits:
                    continue
                for col in self.cols[c.id]:
                    a.transition(f"{k}/ignore[{s}:{c.id}]", "ignore", k, col,
                                 [_name(f"{c.id}/out", col)], [f"{c.id}/nin"],
                                 [f"{k}/state[{s}]"])
        for port, conns in emits.items():
            a.transition(f"{k}.{port}/notified", "notified", f"{k}.{port}", None,
                         [f"{k}.{port}/sent"] + [f"{c.id}/nout" for c in conns],
                         [f"{k}.{port}/enabled"])

    # -- all ---------------------------------------------------------------------------

    def run(self, name: str) -> Net:
        self._colour_sets()
        for n in self.flat.nodes.values():
            if n.kind == "node" or (n.kind == "env" and n.env is not None
                                    and n.env.kind != "*E"):
                self.node(n)
            elif n.kind == "env":
                self.env_event(n)
            elif n.kind == "relay":
                self.relay(n)
            else:
                self.fsm(n)
        for c in self.flat.conns:
            self.connection(c)
        return self.acc.build(name)


def _side(n: FlatNode) -> Side:
    return "env" if n.kind == "env" else "node"


def _colour_order(colour: Colour) -> tuple[int, str]:
    return (1 if colour == BOTTOM else 0, colour or "")


def _label(parts: list[Colour], act: Colour) -> Colour:
    shown = [str(p) for p in parts if p is not None]
    if not shown and act is None:
        return None
    return ";".join(x for x in (",".join(shown), act) if x)


def _check_level(graph: Graph, level: Level) -> None:
    """Refuse a graph that uses features above ``level``."""
    def refuse(what: str, node: str | None, port: str | None) -> CompileError:
        return CompileError(f"graph {graph.name!r} cannot compile at level {level!r}: "
                            f"{what}", node=node, port=port)

    if LEVELS.index(level) < LEVELS.index("afg"):
        for inst in graph.nodes.values():
            if inst.active:
                raise refuse(f"node {inst.id!r} is marked active (activity needs 'afg')",
                             inst.id, None)
        for c in graph.connections:
            if c.active:
                raise refuse(f"connection {c.id} is active (activity needs 'afg')",
                             c.dst.owner, c.dst.port)
        for p in graph.ports.values():
            if p.init:
                raise refuse(f"init port {'*' + p.name!r} needs 'afg'", None, "*" + p.name)
    if level == "sdf+":
        for inst in graph.nodes.values():
            if inst.is_subgraph:
                raise refuse(f"node {inst.id!r} is a sub-graph (sub-graphs need 'hfg')",
                             inst.id, None)
        for c in graph.connections:
            if c.is_hybrid:
                raise refuse(f"connection {c.id} is hybrid (hybrid connections need 'hfg')",
                             c.dst.owner, c.dst.port)
        if graph.ports:
            name = next(iter(graph.ports))
            raise refuse(f"graph port {'*' + name!r} needs 'hfg'", None, "*" + name)
    if level == "afg" and graph.fsms:
        name = next(iter(graph.fsms))
        raise refuse(f"FSM {name!r}: an AFG has no FSM", name, None)


def compile_graph(graph: Graph, level: Level | None = None, *, colours: bool = False,
                  pruning: bool | Mapping[str, bool] = True) -> Net:
    """The Petri net of ``graph`` (SEMANTICS.md sections 1-4, 6, 8, 9 and 11).

    Parameters
    ----------
    graph
        A valid graph; rules that need the whole graph (a synchronous cycle) are checked
        again here.
    level
        ``"sdf+"``, ``"hfg"`` or ``"afg"``; defaults to the graph's level.  A graph using a
        feature above ``level`` is refused; activity is compiled only at ``"afg"``.
    colours
        ``False``: the flow level (tokens carry nothing).  ``True``: the colour level of
        section 6 (``⊥`` with execution pruning, and activity at ``"afg"``), unfolded into a
        plain net whose variant places and transitions carry ``logical`` and ``colour``.
    pruning
        At the colour level: ``True`` prunes where :func:`analyse_pruning` allows it,
        ``False`` never; a mapping ``{node id: bool}`` overrides the analysis per node
        (``{"k": True}`` forces pruning on ``k``, as figure 3.17 needs).

    Examples
    --------
    >>> from petriflow.graph import Graph, node
    >>> @node
    ... def camera() -> int: ...
    >>> @node
    ... def show(image: int) -> None: ...
    >>> g = Graph("demo")
    >>> cam, out = g.add(camera, "cam"), g.add(show, "show")
    >>> _ = g.connect(cam.out, out.image)
    >>> net = compile_graph(g)
    >>> net
    Net('demo', places=16, transitions=11, arcs=32)
    >>> sorted(p.name for p in net.places if p.element == "cam")
    ['cam/busy', 'cam/enabled', 'cam/lock', 'cam/sent']
    """
    if level is None:
        level = graph.level
    if level not in LEVELS:
        raise CompileError(f"level {level!r} is unknown; levels are: {', '.join(LEVELS)}")
    graph.validate()
    _check_level(graph, level)
    flat = flatten(graph)
    # pruning only shapes the colour level; the flow level never needs the analysis
    info = pruning_of(flat) if colours or isinstance(pruning, Mapping) else {}
    if isinstance(pruning, Mapping):
        unknown = [k for k in pruning if k not in info]
        if unknown:
            raise GraphError(f"pruning names node {unknown[0]!r}, which graph {graph.name!r} "
                             f"does not have; its nodes are: {', '.join(info) or 'none'}",
                             node=unknown[0], rule="unknown-node")
        prune = {k: pruning.get(k, i.may_prune) for k, i in info.items()}
    else:
        prune = {k: bool(pruning) and i.may_prune for k, i in info.items()}
    compiler = _Compiler(flat, colours, level == "afg", prune)
    return compiler.run(graph.name)
