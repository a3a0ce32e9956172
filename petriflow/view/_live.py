"""The live run behind the page: one :class:`Runtime` on a thread of its own.

The runtime's token game runs on the run thread in short pieces (:data:`PIECE` seconds);
after each piece the thread takes a :class:`Capture`, the page's view of the run, so the
server never reads the runtime while it fires.  Start, pause, single-step and stop come
from the server's threads and take :attr:`LiveRun.lock`; ``set_param`` is the runtime's
own thread-safe call.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from petriflow.errors import ContractError, NodeError, RunError
from petriflow.graph import Graph
from petriflow.runtime import RealClock, Runtime, Tap
from petriflow.view._state import message_view, param_widget, parse_param, rates

if TYPE_CHECKING:
    from petriflow.robots import SimLink

__all__ = ["Capture", "LiveRun", "world_shapes", "world_state"]

#: Seconds of one piece of the run between two captures.
PIECE = 0.05
#: Seconds a pause or stop waits for the handler under way to return.
STOP_GRACE = 5.0
#: Messages a tap keeps for the page.
TAP_KEEP = 60
#: Points of a trajectory sent to the page (longer ones are thinned out).
TRAJECTORY_POINTS = 600
#: Laser beams drawn per scan (the others are left out).
LASER_BEAMS = 120

State = Literal["idle", "running", "paused", "finished", "failed"]


@dataclass(frozen=True)
class Capture:
    """The page's view of the run at one moment (JSON-ready)."""

    state: State
    data: dict[str, Any] = field(default_factory=dict)


def world_shapes(link: SimLink) -> dict[str, Any]:
    """The still parts of ``link``'s simulated world, in metres: walls, boxes, cylinders,
    holes, named locations and its bounds."""
    world = link.sim.world
    xmin, ymin, xmax, ymax = world.bounds()
    return {
        "bounds": [xmin, ymin, xmax, ymax],
        "walls": [[*w.start, *w.end] for w in world.walls],
        "boxes": [box.corners().tolist() for box in world.boxes],
        "cylinders": [[*c.center, c.radius] for c in world.cylinders],
        "holes": [[list(p) for p in h.polygon] for h in world.holes],
        "locations": [[name, pose.x, pose.y] for name, pose in world.locations],
    }


def world_state(link: SimLink) -> dict[str, Any]:
    """What moves in ``link``'s world now: each robot's pose, footprint, trajectory and
    laser hits (world coordinates), the containers and people, and the mission log."""
    from petriflow.sim import LaserScanner

    sim, world = link.sim, link.sim.world
    robots = []
    for name in sim.robots:
        robot = sim.robot(name)
        pose = robot.pose
        traj = sim.trajectory(name)[:, 1:3]
        stride = max(1, math.ceil(len(traj) / TRAJECTORY_POINTS))
        hits: list[list[float]] = []
        for (owner, _), sensor in link.sensors.items():
            if owner != name or not isinstance(sensor, LaserScanner):
                continue
            ranges = sensor.scan(sim.world_for(name), pose)
            step = max(1, len(ranges) // LASER_BEAMS)
            for k in range(0, len(ranges), step):
                r = float(ranges[k])
                if math.isfinite(r):
                    a = pose.theta + sensor.angle_min + k * sensor.resolution
                    hits.append([pose.x + r * math.cos(a), pose.y + r * math.sin(a)])
        robots.append({"name": name, "x": pose.x, "y": pose.y, "theta": pose.theta,
                       "radius": robot.radius, "trajectory": traj[::stride].tolist(),
                       "laser": hits})
    containers = [c.body().corners().tolist() for c in world.containers]
    people = []
    for person in world.people:
        where = person.pose(world.time)
        people.append([where.x, where.y, person.torso_radius])
    return {"time": sim.time, "robots": robots, "containers": containers, "people": people,
            "log": [f"{t:.1f} s: {text}" for t, text in link.log[-8:]],
            "finished": link.finished}


class LiveRun:
    """Start, pause, single-step and stop runs of the graph ``make()`` builds.

    ``make`` returns a fresh ``(graph, link)`` for every start (``link`` the mission's
    :class:`~petriflow.robots.SimLink`, or ``None``).  Node failures disable the
    node and show as incidents, so that one faulty node does not end a session.
    """

    def __init__(self, make: Callable[[], tuple[Graph, SimLink | None]]) -> None:
        self._make = make
        self.lock = threading.RLock()
        self.runtime: Runtime | None = None
        self.link: SimLink | None = None
        self._taps: dict[str, Tap] = {}
        self._thread: threading.Thread | None = None
        self._go = False
        self._state: State = "idle"
        self._error: str | None = None
        self._counts: dict[str, int] = {}
        self._runs: dict[str, int] = {}
        self._last = time.monotonic()
        self._rates: dict[str, float] = {}
        self._node_hz: dict[str, float] = {}
        self._ran: list[str] = []
        self._began = 0.0
        self.capture = Capture("idle")

    # -- commands (server threads) --------------------------------------------------------

    def _ensure(self) -> Runtime:
        if self.runtime is None:
            graph, self.link = self._make()
            rt = Runtime(graph, clock=RealClock(), on_error="disable")
            self._taps = {c.id: rt.tap(c.id, maxlen=TAP_KEEP) for c in graph.connections}
            self.runtime, self._error = rt, None
            self._began = rt.clock.now()
            self._counts, self._runs, self._last = {}, {}, time.monotonic()
        return self.runtime

    def start(self) -> Capture:
        """Run (on) until paused or stopped."""
        with self.lock:
            if self._state == "running":
                return self.capture
            self._ensure()
            self._go, self._state = True, "running"
            self._thread = threading.Thread(target=self._loop, name="petriflow-view-run",
                                            daemon=True)
            self._thread.start()
            return self._take()

    def pause(self) -> Capture:
        """Let the run thread finish its piece and wait there."""
        with self.lock:
            self._halt()
            if self._state == "running":
                self._state = "paused"
            return self._take()

    def step(self) -> Capture:
        """Fire one transition (pausing a running run first)."""
        with self.lock:
            self._halt()
            rt = self._ensure()
            if self._state in ("idle", "running"):
                self._state = "paused"
            if self._state == "paused":
                self._piece(rt, steps=1, duration=None)
            return self._take()

    def stop(self) -> Capture:
        """End the run: the next start begins a fresh one."""
        with self.lock:
            self._halt()
            if self.runtime is not None:
                self.runtime.close()
            self.runtime, self.link, self._taps = None, None, {}
            self._state = "idle"
            return self._take()

    def set_param(self, node: str, name: str, raw: Any) -> Any:
        """Set parameter ``name`` of ``node`` from the page's value ``raw``; the value set.

        Raises the runtime's :class:`~petriflow.errors.GraphError` (unknown node or
        parameter, a value of the wrong type), changing nothing.
        """
        with self.lock:
            rt = self._ensure()
        decl = rt.node(node).spec
        widget = next((param_widget(p.type) for p in decl.params if p.name == name), "json")
        value = parse_param(raw, widget)
        rt.set_param(node, name, value)
        return rt.get_param(node, name)

    def params(self) -> dict[str, dict[str, Any]]:
        """The current parameter values of the running graph's nodes (empty before a run)."""
        rt = self.runtime
        if rt is None:
            return {}
        return {k: {p.name: rt.get_param(k, p.name) for p in inst.spec.params}
                for k, inst in rt.graph.nodes.items() if not inst.is_subgraph}

    def tap(self, connection: str) -> dict[str, Any]:
        """The last messages on ``connection``, newest last, as the page draws them."""
        with self.lock:
            rt = self._ensure()
        tap = self._taps.get(connection)
        if tap is None:
            rt.tap(connection)  # raises the runtime's error naming the connections
            raise RunError(f"connection {connection!r} was added after the run started; "
                           f"stop and start the run to tap it")
        shown = [{"step": m.step, "time": m.time, "colour": m.colour,
                  **message_view(m.message)} for m in tap.messages]
        return {"connection": connection, "count": tap.count, "messages": shown}

    def close(self) -> None:
        """Stop the run and its thread (the server's shutdown)."""
        self.stop()

    # -- the run thread ---------------------------------------------------------------------

    def _halt(self) -> None:
        thread, self._go = self._thread, False
        if self.runtime is not None:
            self.runtime.stop()
        if thread is not None and thread is not threading.current_thread():
            # the run returns after the handler under way; one that does not return
            # cannot be stopped: its (daemon) thread is left to finish, the run is over
            thread.join(STOP_GRACE)
            if thread.is_alive():
                self._state = "failed"
                self._error = (f"a node's handler did not return within {STOP_GRACE} s of "
                               f"the stop; its thread is left to finish and the run is over")
                self.runtime = None
        self._thread = None

    def _loop(self) -> None:
        rt = self.runtime
        while self._go and rt is not None:
            if not self._piece(rt, steps=None, duration=PIECE):
                self._go = False
            # a command holding the lock may be waiting for this thread to end (pause,
            # stop): then it takes the capture itself, and this thread must not wait
            if self.lock.acquire(timeout=0.2):
                try:
                    self._take()
                finally:
                    self.lock.release()

    def _piece(self, rt: Runtime, steps: int | None, duration: float | None) -> bool:
        """One piece of the run; whether the run may go on."""
        try:
            report = rt.run(steps=steps, duration=duration)
        except (NodeError, ContractError, RunError) as error:
            self._state, self._error = "failed", str(error)
            return False
        if self.link is not None and self.link.finished:
            self._state = "finished"
            return False
        if report.reason == "dead":
            self._state, self._error = "finished", "nothing can fire any more"
            return False
        return True

    def _take(self) -> Capture:
        """A new :attr:`capture` of the runtime (between pieces, under :attr:`lock`)."""
        rt = self.runtime
        if rt is None:
            self.capture = Capture(self._state, {"error": self._error})
            return self.capture
        now = time.monotonic()
        counts = {c: tap.count for c, tap in self._taps.items()}
        profile = rt.profile()
        runs = {k: p.count for k, p in profile.items()}
        if now - self._last >= 0.25 or not self._rates:
            self._rates = rates(self._counts, counts, now - self._last)
            self._node_hz = rates(self._runs, runs, now - self._last)
            self._ran = [k for k, n in runs.items() if n > self._runs.get(k, 0)]
            self._counts, self._runs, self._last = counts, runs, now
        snap = rt.snapshot()
        data: dict[str, Any] = {
            "steps": rt.steps, "time": snap.time - self._began, "error": self._error,
            "nodes": {k: {"state": s.state, "handler": s.handler, "active": s.active}
                      for k, s in snap.nodes.items()},
            "ran": self._ran,
            "connections": {c: s.stage for c, s in snap.connections.items()},
            "rates": self._rates, "node_hz": self._node_hz, "counts": counts,
            "profile": {k: {"count": p.count, "mean_ms": p.mean * 1e3, "max_ms": p.max * 1e3,
                            "errors": p.errors} for k, p in profile.items()},
            "incidents": [str(i) for i in rt.incidents[-10:]],
        }
        if self.link is not None:
            data["world"] = world_state(self.link)
        self.capture = Capture(self._state, data)
        return self.capture
