"""How a handler's run starts, where it runs, and how its result comes back.

A ``ti`` or slot ``fire`` hands a :class:`~petriflow.runtime._handlers.Job` its inputs; the
job runs on the token-game thread (sequential scheduler, or a short node of the threaded
one) or on its group's :class:`~petriflow.runtime._handlers.Worker`, which hands it back
through ``_done``.  Taking a job in (:meth:`Jobs._complete`) profiles it, checks the contract
and queues what the run owes the net (``_owed``).  What other threads send the token game
(fed messages, breaches outside a handler) arrives through ``_inbox``; the watchdog reports
handlers past their deadline.
"""

from __future__ import annotations

import math
import time
from collections import deque
from typing import Any

from petriflow.errors import ContractError, NodeError
from petriflow.runtime._calls import NodeCalls
from petriflow.runtime._contract import closing, outputs
from petriflow.runtime._handlers import INLINE_BELOW, MEASURED_RUNS, Job, Live, Worker
from petriflow.runtime._report import HandlerTally, Incident
from petriflow.runtime._text import describe, describe_error

__all__ = ["Jobs"]


class Jobs(NodeCalls):
    """Starting and taking in handler runs (see the module)."""

    def _start_workers(self) -> None:
        for live in self._live.values():
            if live.obj is not None and live.group not in self._workers:
                worker = Worker(live.group, self)
                self._workers[live.group] = worker
                worker.start()

    def _start(self, live: Live, t: int) -> None:
        """A ``ti`` or slot ``fire`` fired: hand the handler its inputs."""
        pn = live.plan
        if live.rate is not None:
            for u in pn.starts:
                self._disarm(u)
            self._schedule(pn.id, self.clock.now() + 1.0 / live.rate)
        if t in pn.slot_fires:
            slot, key, place = pn.slot_fires[t]
            job = Job(live, slot, key, (self._vals[place],))
        else:
            vals = self._vals
            places, params, taken = live.args[t]
            for p, name in params:
                if vals[p] is not None:
                    self._set_param(live, name, vals[p])
            job = Job(live, "process", "process", tuple([vals[p] for p in places]))
            for p in taken:
                vals[p] = None
        live.job = job
        if live.obj is None:
            self._environment(live, job)
            self._complete(job)
        elif self._threaded and not live.inline:
            self._inflight += 1
            self._workers[live.group].submit(job)
        else:
            self._safe = True
            self._execute(job)
            self._safe = False
            if live.inline and not live.declared and job.duration >= INLINE_BELOW:
                live.inline = None  # it ran long: back to its thread, measured anew
                live.measured = 0
            self._complete(job)

    def _environment(self, live: Live, job: Job) -> None:
        """The handlers of top-level graph ports: data in, data out, events out."""
        pn = live.plan
        port = pn.port
        if port is None:
            raise AssertionError(f"environment node {pn.id!r} without its graph port")
        if port.kind == "*O":
            job.result = live.queue.popleft()
            if live.queue:
                for u in pn.starts:
                    self._arm(u)
            else:
                for u in pn.starts:
                    self._disarm(u)
        else:
            # what the graph sends out waits at its port until taken (Runtime.take)
            self._received.setdefault(port.name, deque()).append(
                job.args[0] if job.args else None)

    def _execute(self, job: Job) -> None:
        """Run one handler (on whatever thread the scheduler chose)."""
        live = job.node
        obj = live.obj
        began = time.perf_counter()
        job.began, job.running = began, True
        try:
            if job.handler == "process":
                job.result = obj.process(*job.args)
            else:
                decl = live.plan.spec.port(job.handler) if live.plan.spec else None
                name = getattr(decl, "handler", None) or job.handler
                job.result = getattr(obj, name)(*job.args)
        except BaseException as error:  # node code may raise anything; reported, not lost
            job.error = error
        job.running = False
        job.duration = time.perf_counter() - began

    def _finished(self, job: Job) -> None:
        """A worker finished ``job``: hand it to the token-game thread."""
        with self._wake:
            self._done.append(job)
            self._wake.notify_all()

    def _settle(self, deadline: float | None) -> None:
        """Wait for the handlers still running on workers and take in their results
        (without firing), so that between runs no node code runs; with a ``deadline``
        (``time.perf_counter``), no longer than until then."""
        while self._inflight:
            with self._wake:
                if not self._done:
                    wait = 0.05 if deadline is None else \
                        min(0.05, deadline - time.perf_counter())
                    if wait <= 0:
                        return
                    self._safe = True
                    try:
                        self._wake.wait(wait)
                    finally:
                        self._safe = False
            while self._done:
                self._inflight -= 1
                self._complete(self._done.popleft())

    def _drain(self) -> None:
        while self._done:
            self._inflight -= 1
            self._complete(self._done.popleft())
        while self._inbox:
            what, port, value = self._inbox.popleft()
            self._deliver(what, port, value)

    def _deliver(self, what: str, port: str, value: Any) -> None:
        if what == "breach":  # node code broke its contract outside its handlers
            node = self._live.get(port)
            if node is not None and not node.disabled:
                self._fail(node, value, "contract", value.port)
            return
        live = self._live["*" + port]
        live.queue.append(value)
        pn = live.plan
        for t in (*pn.starts, *pn.event_places):
            self._arm(t)

    def _complete(self, job: Job) -> None:
        """The handler returned: check the contract, then queue its events and its end."""
        live = job.node
        pn = live.plan
        if live.obj is not None:
            duration = job.duration
            live.count += 1
            live.total += duration
            if duration > live.longest:
                live.longest = duration
            tally = live.tallies.get(job.handler)
            if tally is None:
                tally = live.tallies[job.handler] = HandlerTally()
            tally.add(duration)
            if live.inline is None:
                # the shortest run: on a thread a run's time includes waiting for the GIL
                live.measured += 1
                live.measure = min(live.measure, job.duration)
                if live.measured >= MEASURED_RUNS:
                    live.inline = live.measure < INLINE_BELOW
                    live.measure = math.inf
        if live.disabled:
            return
        if job.breach is not None:  # first, even when the code caught the error and went on
            self._fail(live, job.breach, "contract", job.breach.port)
            return
        if job.error is not None:
            error = job.error
            where = "process" if job.handler == "process" else f"slot {job.handler!r}"
            if isinstance(error, KeyboardInterrupt):
                # the user's interrupt, not the node's fault: it stops the run whatever the
                # policy, and goes on up once the run's state says where it stopped
                interrupted = NodeError(f"node {pn.id!r} was interrupted in {where}",
                                        node=pn.id)
                interrupted.__cause__ = error
                self._fail(live, interrupted, "node-error", None, stop=True)
                raise error
            # anything else node code raises is the node's failure, SystemExit included
            wrapped = NodeError(f"node {pn.id!r} raised in {where}: {describe_error(error)}",
                                node=pn.id)
            wrapped.__cause__ = error
            self._fail(live, wrapped, "node-error", None)
            return
        try:
            end: tuple[str, Any]
            sent: dict[str, Any] | None = None  # the messages of a process run
            if job.handler == "process":
                sent = outputs(live, job)
                end = ("to", sent)
            else:
                if job.result is not None:
                    raise ContractError(f"node {pn.id!r}: slot {job.handler!r} returned "
                                        f"{describe(job.result)}; a slot sends by events, not "
                                        f"by returning", node=pn.id, port=job.handler)
                end = ("done", job.key)
            # a handler whose contract lets it trigger nothing closes nothing
            closed = closing(live, job) if live.may.get(job.handler) != () else []
        except ContractError as error:
            self._fail(live, error, "contract", error.port)
            return
        if job.events:
            live.pending.extend(("event", e) for e in job.events)
        if closed:
            live.pending.extend(("none", g) for g in closed)
        if live.pending or sent is None:
            live.pending.append(end)
            self._advance(live)
        else:  # a run that owes only its to: what _advance does for it, without the queue
            live.armed_item = end
            self._arm_to(live, self._activity(pn), sent)

    def _overdue(self) -> None:
        """Report each handler running past its node's deadline, once (watchdog thread)."""
        now = time.perf_counter()
        for k, live in list(self._live.items()):
            job, deadline = live.job, live.deadline
            if job is None or deadline is None or not job.running or job.overrun:
                continue
            took = now - job.began
            if took > deadline:
                job.overrun = True
                where = "process" if job.handler == "process" else f"slot {job.handler!r}"
                self._incidents.append(Incident(
                    self._steps, k, None, "overrun",
                    f"node {k!r} has run {where} for {took:.3g} s, past its deadline of "
                    f"{deadline:.3g} s; it is still running", "reported"))
