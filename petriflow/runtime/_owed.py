"""What a handler's run owes the net once it returns, and what a failure takes back.

A finished run queues what it must still fire (``pending``): an ``e/fire`` per event it
triggered, a ``g/none`` per exclusive group it left closed, and its ``to`` variant (the
node's choice of messages) or its slot's ``done``; :meth:`Owed._advance` arms them one at a
time, in the variant of the node's activity and of this run's busy colour.  A failing node
(:meth:`Owed._fail`) loses what it owed and is disabled or stops the run.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, Literal

from petriflow.errors import ContractError, PetriflowError
from petriflow.runtime._contract import gate_closed
from petriflow.runtime._handlers import Live
from petriflow.runtime._plan import BOTTOM, PlanNode
from petriflow.runtime._report import Incident
from petriflow.runtime._segments import Recording

__all__ = ["Owed"]

#: the choices of a node with one output: a message, or ``⊥``
_MESSAGE: tuple[str, ...] = ("B",)
_NO_MESSAGE: tuple[str, ...] = (BOTTOM,)


class Owed(Recording):
    """A node's owed transitions and its failures (see the module)."""

    def _fail(self, live: Live, error: PetriflowError, kind: Literal["node-error", "contract"],
              port: str | None, *, stop: bool = False) -> None:
        """Record a node failure and apply the policy (``stop``: whatever the policy)."""
        live.errors += 1
        action: Literal["stopped", "disabled"] = "stopped" if stop or self.on_error == "stop" \
            else "disabled"
        self._incidents.append(Incident(self._steps, live.plan.id, port, kind, str(error),
                                        action))
        live.disabled = True
        live.pending.clear()
        for t in live.plan.starts:
            self._disarm(t)
        if live.armed >= 0:
            self._disarm(live.armed)
        if action == "stopped":
            self._error = error
            self._stop = True

    def _stop_run(self, error: ContractError) -> None:
        """Stop the run for a breach outside node code (an iterating sub-graph node fed
        what it cannot iterate); it is an incident like any, and :meth:`run` raises it."""
        self._incidents.append(Incident(self._steps, error.node or "", error.port, "contract",
                                        str(error), "stopped"))
        self._error = error
        self._stop = True

    def _activity(self, pn: PlanNode) -> int:
        if pn.activity is None:
            return -1
        active, inactive = pn.activity
        return active if self._marks[active] else inactive

    def _advance(self, live: Live) -> None:
        """Arm the next transition the finished handler owes the net."""
        pn = live.plan
        while live.pending:
            item = live.pending.popleft()
            what, value = item
            live.armed_item = item
            act = self._activity(pn)
            if what == "event":
                event, message = value
                variants = pn.events.get((event, live.job.key if live.job else ""))
                if not variants:
                    continue  # an event without connections: nothing to fire
                found = self._of_this_run(u for a, u in variants if a in (act, -1))
                t = -1 if found is None else found
                if t < 0:
                    self._fail(live, ContractError(
                        f"node {pn.id!r} triggered event {event!r} while inactive; its "
                        f"contract (activity={pn.spec.activity if pn.spec else None!r}) "
                        f"allows events only while active", node=pn.id, port=event),
                        "contract", event)
                    return
                live.armed, live.armed_value = t, message
            elif what == "none":
                t = pn.group_none.get((value, live.job.key if live.job else ""), -1)
                if t < 0:
                    continue  # no member of the group is connected: nothing to close
                live.armed, live.armed_value = t, None
            elif what == "to":
                self._arm_to(live, act, value)
                return
            else:
                t = pn.slot_done.get(value, -1)
                if t < 0:
                    continue  # the slot's connection was removed while its handler ran
                live.armed, live.armed_value = t, None
            self._arm(live.armed)
            return
        live.armed_item = None
        live.job = None

    def _arm_to(self, live: Live, act: int, outputs: dict[str, Any]) -> None:
        """Arm the ``to`` variant of the run's messages (the node fails if there is none)."""
        t = self._to_variant(live, act, outputs)
        if t >= 0:
            live.armed, live.armed_value = t, outputs
            self._arm(t)

    def _of_this_run(self, variants: Iterable[int]) -> int | None:
        """The variant whose busy place is the marked one: a run remembers in its busy
        colour what it received when the node forwards activity."""
        busy, marks = self._busy, self._marks
        for t in variants:
            for p in busy[t]:
                if not marks[p]:
                    break
            else:
                return t
        return None

    def _to_variant(self, live: Live, act: int, outputs: dict[str, Any]) -> int:
        pn = live.plan
        ports = pn.out_ports
        if len(ports) == 1:
            choice = _MESSAGE if outputs.get(ports[0]) is not None else _NO_MESSAGE
        else:
            choice = tuple(["B" if outputs.get(p) is not None else BOTTOM for p in ports])
        t = self._of_this_run(pn.to_variants.get((act, choice), ()))
        if t is not None:  # the common case, first of the keys below
            return t
        for key in ((act, choice), (-1, choice), (act, (BOTTOM,) * len(choice))):
            t = self._of_this_run(pn.to_variants.get(key, ()))
            if t is not None and (key[1] == choice or gate_closed(pn, act)):
                return t
        port = next((p for p, c in zip(pn.out_ports, choice, strict=True) if c == "B"), None)
        self._fail(live, ContractError(f"node {pn.id!r}: the net has no 'to' for the choice "
                                       f"{dict(zip(pn.out_ports, choice, strict=True))} in "
                                       f"its activity state", node=pn.id, port=port),
                   "contract", port)
        return -1

    def _finish_step(self, live: Live, t: int) -> None:
        """A ``to`` or ``done`` fired: put the messages on the connections."""
        self._armed[t] = False
        places = live.plan.to_places.get(t)
        if places:
            outputs = live.armed_value
            vals = self._vals
            for p, port in places:
                vals[p] = outputs[port]
        # the messages are on the connections now: the node holds none of them (it kept
        # its last output until its next run, a frame per node on a camera's chain)
        live.armed, live.armed_item, live.armed_value = -1, None, None
        live.job = None

    def _event_fired(self, live: Live, t: int) -> None:
        pn, vals = live.plan, self._vals
        if pn.kind == "env":
            # a top-level event port: init fires once by itself, the others when fed
            value = live.queue.popleft() if live.queue else None
            if not live.queue and not (pn.port is not None and pn.port.init):
                self._armed[t] = False
            for p in pn.event_places[t]:
                vals[p] = value
            return
        self._armed[t] = False
        for p in pn.event_places[t]:
            vals[p] = live.armed_value
        live.armed, live.armed_item, live.armed_value = -1, None, None
        self._advance(live)

    def _none_fired(self, live: Live, t: int) -> None:
        """The run closed an exclusive group without triggering a member."""
        self._armed[t] = False
        live.armed, live.armed_item = -1, None
        self._advance(live)
