"""One part of a deployed graph: petriflow's runtime over the part's share of the net.

The part builds the whole graph's :class:`~petriflow.runtime.Runtime` (the one compiled
net; the node objects of its own part only) and keeps only its share of the marking:
places another part takes are emptied at the start, so the transitions of other parts are
never enabled here.  When one of its own
transitions puts a token on a place another part takes (a connection's ``c/buf[...]`` or
``c/nback``: see :mod:`petriflow.deploy._partition`), the token leaves the local marking
and goes, with its message, on the link's dora output; a token that arrives on a link's
dora input is put on its place.  So the parts together play the token game of the one
net, and each part's record is its own firing sequence of it.

A control output ``ctl`` goes to every other part: ``end`` (this part ends, and why) and,
while the part's token game runs, a beat every quarter of ``answer_timeout``.  A part ends
when its ``duration`` (counted on its clock from when every other part has spoken) or
``steps`` is up, when the mission it holds is finished (the part with a mission's
simulation, :mod:`petriflow.deploy._mission`), when dora stops the dataflow, or when another
part ends; it fails with :class:`~petriflow.errors.PartError` when a node fails here, when
dora reports another part failed (``NODE_FAILED``), when another part's control input
closes and dora reports it failed, or when another part sends nothing for ``answer_timeout``
seconds.  Either way it writes its record before it exits.

A part runs on the wall clock (a simulated clock holds only in a deployment of one part);
there its runtime returns where it would sleep to its next timer (``run(wait=False)``) and
the part waits on dora's event stream until that timer is due, so that a tick never waits
on a token that has arrived.
"""

from __future__ import annotations

import heapq
import json
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from petriflow.deploy._codec import decode, encode, message_types
from petriflow.deploy._partition import Link, Partition
from petriflow.errors import PartError, PetriflowError, RunError
from petriflow.graph import Graph, conforms, type_name
from petriflow.runtime import Clock, Record, Runtime, SimClock, save_record

__all__ = ["MissionLink", "PartOutcome", "Share", "run_part"]


class MissionLink(Protocol):
    """What a part asks of the link of a mission it holds (a
    :class:`petriflow.robots.SimLink`: the deployment layer does not import the robots')."""

    finished: bool
    outcome: str | None

#: firings per slice of the token game between two looks at the dora event stream
_SLICE = 256
#: payloads up to this many bytes go by ``send_output``; larger ones are written once
#: into dora's shared memory by ``send_output_raw``
_RAW_FROM = 1 << 16
#: seconds a part waits for another's first message beyond ``answer_timeout``
STARTUP_GRACE = 5.0
#: seconds a part waits, after another's control input closed without its end, for dora
#: to say that it failed (else it ended cleanly)
CLOSE_GRACE = 2.0


@dataclass(frozen=True, slots=True)
class PartOutcome:
    """How a part's run ended: ``reason``, the part's own ``firings``, the tokens it
    ``sent`` to other parts and ``received`` from them, the ``incidents`` of its nodes (as
    the runtime's :attr:`~petriflow.runtime.Runtime.incidents` print); for the part that
    holds a mission, whether the mission ``finished`` (``None`` in the others)."""

    part: str
    reason: str
    firings: int
    sent: int = 0
    received: int = 0
    incidents: tuple[str, ...] = ()
    finished: bool | None = None


class _Elsewhere:
    """What stands for a node of another part: its code never runs in this process."""

    __slots__ = ("node",)

    def __init__(self, node: str) -> None:
        self.node = node

    def __repr__(self) -> str:
        return f"<node {self.node!r} of another part>"


class _PartRuntime(Runtime):
    """A runtime that builds the node objects of its own part only: the nodes of other
    parts (their devices, their models) are built where they run."""

    def __init__(self, graph: Graph, mine: frozenset[str], **options: Any) -> None:
        self._mine = mine
        super().__init__(graph, **options)

    def _instantiate(self, pn: Any) -> Any:
        if pn.id.split(":", 1)[0] not in self._mine:
            return _Elsewhere(pn.id)
        return super()._instantiate(pn)


class Share:
    """A :class:`Runtime` restricted to one part's share of the net.

    ``send(link, index, value)`` is called for each token that leaves for another part
    (``index`` into ``link.places``); :meth:`receive` puts an arriving token on its place.
    ``sent`` and ``received`` count those tokens.
    """

    def __init__(self, graph: Graph, split: Partition, part: str,
                 send: Callable[[Link, int, Any], None], *, seed: int = 0,
                 clock: Clock | None = None) -> None:
        if part not in split.parts:
            raise PartError(f"graph {graph.name!r} has no part {part!r}; its parts are: "
                            f"{', '.join(split.parts)}", part=part)
        self.part = part
        self.split = split
        self.sent = self.received = 0
        mine = frozenset(split.parts[part])
        self.rt = rt = _PartRuntime(graph, mine, seed=seed, clock=clock)
        net = rt.net
        if net.name != split.net.name or len(net.places) != len(split.net.places):
            raise AssertionError("the runtime compiled another net than the partition's")
        for p, owner in enumerate(split.place_part):
            if owner != part and rt._marks[p]:
                rt._set_tokens(p, 0)
        # a foreign rated source would wake this part's token game for nothing
        rt._timers[:] = [x for x in rt._timers if x[2] in mine]
        heapq.heapify(rt._timers)
        self._send = send
        self.types = message_types(graph)
        self.inbound: dict[str, tuple[Link, list[int], list[Any]]] = {}
        ports = {c.id: c.dst.type for c in _connections(graph)}
        for link in split.links_into(part):
            idx = [net.place_index[name] for name in link.places]
            self.inbound[link.id] = (link, idx, [ports.get(link.connection) for _ in idx])
        outgoing: dict[int, list[tuple[int, Link, int]]] = {}
        for link in split.links_from(part):
            for i, name in enumerate(link.places):
                p = net.place_index[name]
                for t in net.producers[p]:
                    if split.transition_part[t] == part:
                        outgoing.setdefault(t, []).append((p, link, i))
        for t, sends in outgoing.items():
            rt._hooks[t] = self._sender(rt._hooks[t], tuple(sends))
        # a transition that sends to another part now runs a hook: it may not be fused
        # into a step with its followers (the follower may be another part's)
        rt._fuse_steps()

    def _sender(self, hook: Callable[[int], None] | None,
                sends: tuple[tuple[int, Link, int], ...]) -> Callable[[int], None]:
        rt = self.rt
        vals, places = rt._vals, rt.net.places

        def send(t: int) -> None:
            if hook is not None:
                hook(t)
            for p, link, i in sends:
                if rt._marks[p]:
                    value = None if places[p].colour in (None, "⊥") else vals[p]
                    rt._set_tokens(p, 0)
                    self.sent += 1
                    self._send(link, i, value)
        return send

    def receive(self, link_id: str, index: int, value: Any) -> None:
        """Put the token of ``link_id``'s ``index``-th place on it, with ``value``."""
        entry = self.inbound.get(link_id)
        if entry is None or not 0 <= index < len(entry[1]):
            raise PartError(f"part {self.part!r} got a token on {link_id!r}[{index}], which "
                            f"is no link into it", part=self.part)
        link, idx, types = entry
        p = idx[index]
        place = self.rt.net.places[p]
        if place.colour not in (None, "⊥") and types[index] is not None \
                and not conforms(value, types[index]):
            raise PartError(f"connection {link.connection!r} delivered a "
                            f"{type(value).__name__} to part {self.part!r}, but its port "
                            f"takes {type_name(types[index])}", part=link.source,
                            connection=link.connection)
        if self.rt._marks[p]:
            raise PartError(f"place {place.name!r} got a second token from part "
                            f"{link.source!r}: the two parts do not run the same net",
                            part=link.source, connection=link.connection)
        self.rt._vals[p] = value
        self.rt._set_tokens(p, 1)
        self.received += 1


def _connections(graph: Graph) -> list[Any]:
    return list(graph.connections)


def _payload(event: Mapping[str, Any]) -> memoryview:
    value = event["value"]
    if value is None or len(value) == 0:
        return memoryview(b"")
    array = value.to_numpy(zero_copy_only=True) if hasattr(value, "to_numpy") else value
    return np.ascontiguousarray(array, dtype=np.uint8).data


class _Peers:
    """What this part knows of the others: when each last spoke, which have ended."""

    def __init__(self, split: Partition, part: str, timeout: float) -> None:
        self.split = split
        self.part = part
        self.timeout = timeout
        now = time.monotonic()
        self.heard = {q: now for q in split.parts if q != part}
        self.ended: dict[str, str] = {}
        self.spoke: set[str] = set()

    def hear(self, peer: str) -> None:
        self.heard[peer] = time.monotonic()
        self.spoke.add(peer)

    def waits_on(self, peer: str) -> str:
        links = [k.connection for k in self.split.links_into(self.part) if k.source == peer]
        links += [k.connection for k in self.split.links_from(self.part) if k.target == peer]
        return ", ".join(dict.fromkeys(links)) or f"no connection of {peer!r}, only the run"

    def first_connection(self, peer: str) -> str | None:
        for k in (*self.split.links_into(self.part), *self.split.links_from(self.part)):
            if peer in (k.source, k.target):
                return k.connection
        return None

    def silent(self) -> str | None:
        now = time.monotonic()
        for q, at in self.heard.items():
            # dora sets a link up with its first message (most of a second): a peer not
            # heard yet gets STARTUP_GRACE more
            allowed = self.timeout + (0.0 if q in self.spoke else STARTUP_GRACE)
            if q not in self.ended and now - at > allowed:
                return q
        return None


def run_part(graph: Graph, split: Partition, part: str, *, record: str | Path | None = None,
             duration: float | None = None, steps: int | None = None,
             answer_timeout: float = 10.0, seed: int = 0, clock: Clock | None = None,
             mission: MissionLink | None = None, node: Any = None) -> PartOutcome:
    """Run ``part`` of ``split`` as a dora node until the run ends; write its record.

    ``clock`` is the runtime's clock (default: the wall clock; a simulated one only for a
    deployment of one part, see :func:`~petriflow.deploy._mission.check_clock`);
    ``mission`` is the :class:`~petriflow.robots.SimLink` of a mission whose simulation
    this part holds: the run ends when the mission is finished.  ``node`` is the dora node
    (default: ``dora.Node()``, as inside ``dora run``).  Raises
    :class:`~petriflow.errors.PartError` naming the part at fault and the connection when
    another part died or went silent, and the node's own error when one of this part's
    nodes failed.
    """
    # the graph is built and compiled before the dora node registers, so that dora's
    # start barrier covers it and no part waits for another one's imports
    share = Share(graph, split, part, lambda *a: None, seed=seed, clock=clock)
    if node is None:
        from dora import Node  # the extra: imported only where a part runs

        node = Node()
    share._send = lambda link, index, value: _send(node, share.types, link, index, value)
    peers = _Peers(split, part, answer_timeout)
    beat_every = answer_timeout / 4
    last_beat = 0.0
    rt = share.rt
    runtime_clock = rt.clock
    simulated = isinstance(runtime_clock, SimClock)

    interrupted = threading.Event()
    previous: Any = None
    if threading.current_thread() is threading.main_thread():
        # a Ctrl-C ends the run after the slice under way, record written; with this
        # handler in place the runtime does not install its own on every slice
        def interrupt(signum: int, frame: object) -> None:
            interrupted.set()
            rt.stop()
        previous = signal.signal(signal.SIGINT, interrupt)
    # a duration counts from when every other part has spoken: dora starts the parts'
    # processes one after another, and a part's own start says nothing of the run's
    deadline = None
    reason = "stopped"
    error: PetriflowError | None = None
    crash = ""
    try:
        while True:
            now = time.monotonic()
            if now - last_beat >= beat_every:
                node.send_output("ctl", b"", {"kind": "beat"})
                last_beat = now
            if mission is not None and mission.finished:
                reason = f"mission finished: {mission.outcome}"
                break
            if deadline is None and duration is not None and \
                    len(peers.spoke) == len(peers.heard):
                deadline = runtime_clock.now() + duration
            if deadline is not None and runtime_clock.now() >= deadline:
                reason = "duration" if mission is None else "mission unfinished: time is up"
                break
            if interrupted.is_set():
                reason = "interrupted"
                break
            left = None if steps is None else steps - rt.steps
            if left is not None and left <= 0:
                reason = "steps"
                break
            chunk = _SLICE if left is None else min(_SLICE, left)
            # a slice is most often the few firings one token enables: the runtime's
            # core, without run()'s report and Ctrl-C set-up (this part handles Ctrl-C)
            if simulated:
                # a simulated clock jumps to the next timer: a slice of firings returns at
                # once, and only the deadline bounds it on the clock
                _, ran = rt._slice(chunk, deadline, True)
            else:
                # on the wall clock the runtime would sleep to its next timer, deaf to the
                # other parts' tokens: it returns instead, and the part waits on dora
                _, ran = rt._slice(chunk, None, False)
            if ran == "dead" and not peers.heard and \
                    not (mission is not None and mission.finished):
                # a part alone: no token can come from anywhere, so nothing fires any more
                reason = "dead"
                break
            wait = 0.0
            if ran in ("dead", "waiting"):
                wait = beat_every
                due = rt.next_timer
                if ran == "waiting" and due is not None:
                    # wake for the next timer: a rated source that fires late also starts
                    # its next period late
                    wait = max(0.0, min(wait, due - runtime_clock.now()))
                if deadline is not None:
                    wait = max(0.0, min(wait, deadline - runtime_clock.now()))
            ended = _events(node, share, peers, wait)
            if ended is not None:
                reason = ended
                break
            silent = peers.silent()
            if silent is not None:
                raise PartError(f"part {silent!r} has not answered for {answer_timeout:g} s "
                                f"(part {part!r} waits on {peers.waits_on(silent)})",
                                part=silent, connection=peers.first_connection(silent))
    except PetriflowError as failure:
        error = failure
        reason = "error"
    except BaseException as failure:
        # anything else (a bug, a failing dora call) goes on up; the others must hear that
        # this part failed, not take its end for a clean one
        crash = f"{type(failure).__name__}: {failure}"
        reason = "error"
        raise
    finally:
        if previous is not None:  # the caller's own Ctrl-C handling, as it was
            signal.signal(signal.SIGINT, previous)
        message = str(error) if error is not None else crash
        # a part that has ended reads no more: a message to it would wait for its exit
        if any(q not in peers.ended for q in peers.heard):
            try:
                culprit = error.part if isinstance(error, PartError) else None
                link = error.connection if isinstance(error, PartError) else None
                node.send_output("ctl", json.dumps({"reason": reason, "error": message,
                                                    "part": culprit,
                                                    "connection": link}).encode(),
                                 {"kind": "end"})
            except Exception as failure:  # the dataflow is going down: the record matters
                print(f"petriflow part {part!r}: could not tell the others it ends: "
                      f"{failure}", file=sys.stderr)
        if record is not None:
            Path(record).parent.mkdir(parents=True, exist_ok=True)
            kept = rt.record  # the part's runtime keeps its record in memory
            save_record(kept if isinstance(kept, Record) else kept.to_record(), record)
    if error is not None:
        raise error
    return PartOutcome(part, reason, rt.steps, share.sent, share.received,
                       tuple(str(i) for i in rt.incidents),
                       None if mission is None else mission.finished)


def _send(node: Any, types: Mapping[str, type], link: Link, index: int, value: Any) -> None:
    meta = {"i": index}
    if value is None:
        node.send_output(link.id, b"", meta)
        return
    total, pieces = encode(value, types)
    if len(pieces) == 1:  # the header alone: no array, no bytes
        node.send_output(link.id, pieces[0][1].tobytes(), meta)
        return
    if total < _RAW_FROM:
        buf = bytearray(total)
        for at, piece in pieces:
            buf[at:at + piece.nbytes] = piece
        node.send_output(link.id, bytes(buf), meta)
        return
    sample = node.send_output_raw(link.id, total, meta)
    view = sample.as_memoryview()
    for at, piece in pieces:
        view[at:at + piece.nbytes] = piece
    view.release()
    sample.send()


def _failure_within(node: Any, seconds: float) -> str | None:
    """The part dora reports failed (``NODE_FAILED``) within ``seconds``, or ``None``."""
    end = time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        event = node.next(timeout=left)
        if event is None:
            return None
        if event["type"] == "NODE_FAILED":
            return str(event.get("id", ""))
    return None


def _events(node: Any, share: Share, peers: _Peers, wait: float) -> str | None:
    """Take what arrived (waiting up to ``wait`` seconds for the first); the reason the
    run ends, or ``None``."""
    # an idle part takes the one event it waited for (the next token, most often) and goes
    # back to its token game; a busy one takes whatever has come meanwhile
    if wait > 0:
        first = node.next(timeout=wait)
        events = [] if first is None else [first]
    else:
        events = list(node.drain())
    for event in events:
        kind = event["type"]
        if kind == "INPUT":
            ident = event["id"]
            meta = event.get("metadata") or {}
            if ident.startswith("ctl_"):
                peer = ident[4:]
                peers.hear(peer)
                if meta.get("kind") == "end":
                    info = json.loads(bytes(_payload(event)) or b"{}")
                    peers.ended[peer] = info.get("reason", "")
                    if info.get("error"):
                        # the first part to see a fault names it; the others pass it on
                        culprit = info.get("part") or peer
                        lead = "" if info.get("part") else f"part {peer!r} failed: "
                        raise PartError(f"{lead}{info['error']} (reported by part {peer!r}; "
                                        f"part {share.part!r} waits on "
                                        f"{peers.waits_on(peer)})", part=culprit,
                                        connection=info.get("connection")
                                        or peers.first_connection(peer))
                    return f"part {peer!r} ended ({info.get('reason', '')})"
                continue
            link = share.inbound.get(ident)
            if link is None:
                raise PartError(f"part {share.part!r} got input {ident!r}, which is no link "
                                f"of its", part=share.part)
            peers.hear(link[0].source)
            data = _payload(event)
            try:
                value = decode(data, share.types) if len(data) else None
            except RunError as error:
                raise PartError(f"connection {link[0].connection!r} from part "
                                f"{link[0].source!r}: {error}", part=link[0].source,
                                connection=link[0].connection) from None
            share.receive(ident, int(meta.get("i", 0)), value)
        elif kind == "INPUT_CLOSED" and str(event.get("id", "")).startswith("ctl_"):
            peer = str(event["id"])[4:]
            if peer in peers.ended:
                continue
            # a part that exits cleanly has ended (its end message may be lost with its
            # process); one that died is reported by dora as NODE_FAILED right after
            failed = _failure_within(node, CLOSE_GRACE)
            if failed is None and peer not in peers.spoke:
                # every part beats at once when its run starts: one that closed before
                # saying anything never ran (its graph file or its set-up failed)
                peers.ended[peer] = "died"
                raise PartError(f"part {peer!r} closed its outputs before it ever spoke: it "
                                f"failed before its run began (see its output in dora's "
                                f"log); part {share.part!r} stops", part=peer,
                                connection=peers.first_connection(peer))
            if failed is None:
                peers.ended[peer] = "closed"
                return f"part {peer!r} ended (its outputs closed)"
            peer, kind = failed, "NODE_FAILED"
            peers.ended[peer] = "died"
            raise PartError(f"part {peer!r} died (dora: {kind}); part {share.part!r} "
                            f"stops: it waits on {peers.waits_on(peer)}", part=peer,
                            connection=peers.first_connection(peer))
        elif kind == "NODE_FAILED":
            peer = str(event.get("id", ""))
            if peer in peers.ended:
                continue
            peers.ended[peer] = "died"
            raise PartError(f"part {peer!r} died (dora: {kind}); part {share.part!r} "
                            f"stops: it waits on {peers.waits_on(peer)}", part=peer,
                            connection=peers.first_connection(peer))
        elif kind == "STOP":
            return "stopped by dora"
    return None
