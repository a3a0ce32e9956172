"""Hybrid connections, figures 5.3-5.5 of the dissertation, in one deadlock-free graph.

- figure 5.3, an event into an input: the ``button``'s ``pressed`` event starts the
  synchronous chain ``snapshot -> save``; the event may fire again only after that chain
  has notified, so presses never queue up;
- figure 5.4, an output into a slot: ``camera`` and ``lidar`` both publish into the slot
  ``monitor.heartbeat``, a sink that notifies at once, so neither source waits for the
  other;
- figure 5.5, a sub-graph as a node: ``filter`` relays its input through its inner chain
  and its slot ``reset`` to the inner event port ``*reset``; it notifies the outer
  connection only after the inner one has been notified.

    petriflow check examples/hybrid.py
"""

from petriflow import Event, Graph, Node, Slot, node


@node
def camera() -> int:
    """Publish a frame."""
    return 0


@node
def lidar() -> int:
    """Publish a scan."""
    return 0


@node
def smooth(x: int) -> int:
    """Smooth a scan."""
    return x


@node
def save(x: int) -> None:
    """Store a snapshot."""


@node
def snapshot(x: object) -> int:
    """Take a snapshot when asked."""
    return 0


@node
def display(x: int) -> None:
    """Show the filtered scan."""


class Button(Node):
    """A push button: each press is an event."""

    pressed = Event(triggered_by="process")

    def process(self):
        self.trigger("pressed", None)


class Monitor(Node):
    """Counts the messages of every sensor; a slot, so it never holds them up."""

    heartbeat = Slot(int)


class Resettable(Node):
    """Keeps a running state that a reset event clears."""

    reset = Slot()


inner = Graph("filter", level="hfg")
scan, out, reset = inner.add_input("scan", int), inner.add_output("out", int), \
    inner.add_slot("reset")
sm, state = inner.add(smooth, "smooth"), inner.add(Resettable, "state")
inner.connect(scan, sm.x)
inner.connect(sm.out, out)
inner.connect(reset, state.reset)

graph = Graph("hybrid", level="hfg")
button, snap, store = graph.add(Button, "button"), graph.add(snapshot, "snapshot"), \
    graph.add(save, "save")
cam, lid, mon = graph.add(camera, "camera"), graph.add(lidar, "lidar"), \
    graph.add(Monitor, "monitor")
filt, show = graph.add(inner, "filter"), graph.add(display, "display")
graph.connect(button.pressed, snap.x)  # figure 5.3: event -> input
graph.connect(snap.out, store.x)
graph.connect(cam.out, mon.heartbeat)  # figure 5.4: output -> slot
graph.connect(lid.out, mon.heartbeat)
graph.connect(lid.out, filt.scan)  # figure 5.5: a sub-graph relays like a node
graph.connect(filt.out, show.x)
graph.connect(button.pressed, filt.reset)
