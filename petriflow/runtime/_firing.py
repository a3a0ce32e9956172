"""How a step fires: the hot loop, fused steps, and waiting when nothing is enabled.

The loop keeps, per transition, the count of input places (consumed or read) that lack a
token and an index list of the transitions that are enabled *and* armed (a transition that
waits for node code, a clock or the environment is armed when that happened), updated from
the places each firing touched; markings are one mutable list, never copied per step.  The
tables are cached in local variables for the loop's length: every attribute lookup there is
paid per firing.  The bookkeeping that always follows a transition
(:func:`~petriflow.runtime._plan.fused_steps`) fires with it as one step, and each step's
firing runs as the straight-line code :mod:`~petriflow.runtime._compiled` wrote for it;
with ``fused=False`` the loop walks the places of one transition at a time instead.
"""

from __future__ import annotations

import heapq
from typing import Literal

from petriflow.runtime._compiled import compile_steps, unlist
from petriflow.runtime._jobs import Jobs
from petriflow.runtime._plan import FREE, cleared, fused_steps
from petriflow.runtime._report import Reason

__all__ = ["Firing"]


class Firing(Jobs):
    """The firing loop (see the module)."""

    def _fuse_steps(self) -> None:
        """Work out the fused steps (again after a hook was added: a tap)."""
        hooks, kinds = self._hooks, self._plan.kinds
        free = [k == FREE and h is None for k, h in zip(kinds, hooks, strict=True)]
        heads = [h is None for h in hooks]
        self._steps_of = fused_steps(self.net, free, heads, self._moves)
        # a hook may read what its transition consumed: only a transition without one lets
        # go of the messages it moved on at once
        self._clears = [cleared(self.net, (t,), self._moves) if head else ()
                        for t, head in enumerate(heads)]
        self._compiled = compile_steps(self._pre, self._post, self._needers, self._moves,
                                       self._clears, self._steps_of) if self.fused else None

    def _loop(self, limit: int, until: float | None,
              ) -> tuple[int, Reason]:
        marks, missing, armed, pos, sched = (self._marks, self._missing, self._armed,
                                             self._pos, self._sched)
        pre, post, needers, moves, hooks, vals = (self._pre, self._post, self._needers,
                                                  self._moves, self._hooks, self._vals)
        fused_of, forced, clears = self._steps_of, self._forced, self._clears
        compiled = self._compiled
        rnd = self._rng.random
        record = self._firings.append if self.recording else None
        record_all = self._firings.extend if self.recording else None
        done, inbox, timers, clock = self._done, self._inbox, self._timers, self.clock
        code = self._code
        fired, base = 0, self._steps
        expired = until is not None and clock.now() >= until
        while True:
            walk = True
            if forced:
                # the rest of a step fired one by one comes first, whatever else happens
                if fired == limit:
                    return fired, "steps"
                t = forced.popleft()
                armed[t] = True  # disarmed while it waited here: see below
            else:
                if expired:
                    return fired, "duration"
                if self._stop:
                    return fired, "error" if self._error is not None else "stopped"
                if fired == limit:
                    return fired, "steps"
                if done or inbox:
                    self._steps = base + fired
                    self._drain()
                    continue
                if timers and timers[0][0] <= clock.now():
                    self._due()
                n = len(sched)
                if not n:
                    reason = self._idle(until)
                    if reason is not None:
                        return fired, reason
                    continue
                t = sched[int(rnd() * n)] if n > 1 else sched[0]
                step = fused_of[t]
                if compiled is not None and (step is None or limit < 0 or
                                             fired + step.size <= limit):
                    unsafe = compiled[t](marks, missing, pos, sched, armed, vals)
                    if unsafe is not None:
                        self._steps = base + fired
                        p, by = unsafe
                        raise self._unsafe(p, marks[p], by)
                    if step is not None:
                        if record_all is not None:
                            record_all(step.seq)
                        fired += step.size
                        continue  # a fused step runs no hook: its members have none
                    walk = False
                elif step is not None:
                    # the members fire next, by the loop above; disarmed meanwhile, they
                    # stay out of the enabled list as in a fused step, which keeps the
                    # list's order and so the choices the same
                    for u in step.seq[1:]:
                        armed[u] = False
                        forced.append(u)
            if walk:  # one transition, place by place: what a compiled step writes out
                for p in pre[t]:
                    c = marks[p] - 1
                    marks[p] = c
                    if not c:
                        for u in needers[p]:
                            missing[u] += 1
                            if pos[u] >= 0:
                                unlist(u, pos, sched)
                for s, d in moves[t]:
                    vals[d] = vals[s]
                for s in clears[t]:
                    vals[s] = None
                for p in post[t]:
                    c = marks[p] + 1
                    marks[p] = c
                    if c == 1:
                        for u in needers[p]:
                            m = missing[u] - 1
                            missing[u] = m
                            if not m and armed[u]:
                                pos[u] = len(sched)
                                sched.append(u)
                    else:
                        self._steps = base + fired
                        raise self._unsafe(p, c, t)
            if record is not None:
                record(t)
            fired += 1
            hook = hooks[t]
            if hook is not None:
                self._steps = base + fired  # what hooks report as the step
                hook(t)
                # only a handler takes time that matters: the clock is read after each one
                # (the sequential scheduler ran it, the threaded one handed it out), never
                # after the bookkeeping firings in between; what is due at the very end
                # still runs (a simulated clock stands still there until all of it has)
                if code[t] and until is not None and clock.now() > until:
                    expired = True

    def _idle(self, until: float | None,
              ) -> Literal["duration", "dead", "stopped", "waiting"] | None:
        """Nothing is enabled: wait for node code, a timer or the environment (for a timer
        only if the run waits: ``run(wait=False)`` returns ``"waiting"`` instead)."""
        clock = self.clock
        now = clock.now()
        if until is not None and now >= until:
            return "duration"
        if self._inflight:
            with self._wake:
                if not (self._done or self._inbox or self._stop):
                    wait = 0.05 if not self._timers else max(0.0, self._timers[0][0] - now)
                    if until is not None:
                        wait = min(wait, max(0.0, until - now))
                    self._safe = True
                    try:
                        self._wake.wait(min(wait, 0.05))
                    finally:
                        self._safe = False
            return None
        if self._timers:
            due = self._timers[0][0]
            if not self._waits and due > now:
                return "waiting"
            self._safe = True
            try:
                if until is not None and due > until:
                    clock.sleep_until(until)
                    return "duration"
                clock.sleep_until(due)
            finally:
                self._safe = False
            return None
        if self._inbox:
            return None
        return "dead"

    def _due(self) -> None:
        now = self.clock.now()
        while self._timers and self._timers[0][0] <= now:
            _, _, k = heapq.heappop(self._timers)
            live = self._live[k]
            if not live.disabled:
                for t in live.plan.starts:
                    self._arm(t)
