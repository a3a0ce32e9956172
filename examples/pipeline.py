"""A small perception pipeline: every construct of the model, and deadlock-free.

Two sources (``camera``, ``odometry``) feed a synchronous chain: ``undistort``, then
``detect`` (a sub-graph: blur, then threshold, with a graph event ``*found`` raised by the
threshold stage), then ``track``, which joins the detections with the odometry and hands
its result to ``follow`` over an *active* connection: ``track`` starts active and passes
its activity on with each track it publishes.  Events go to slots: ``detect``'s ``found``
and ``track``'s ``lost`` reach the ``logger``'s slots, so the logger never holds the
pipeline up.

    petriflow check examples/pipeline.py --property deadlock,safe,no-dead-transitions

It is not *live* in the strict sense (``--property live`` names the transitions that
stop): activity passes once from ``track`` to ``follow``, so the variants that move it
(``track`` sending while active, ``follow`` taking the +1) never fire again once it has.
"""

from petriflow import Event, Graph, Input, Node, Output, Slot, node


class Image:
    """A camera frame."""


class Mask:
    """Pixels that belong to an obstacle."""


class Pose:
    """Where the robot is."""


class Track:
    """An obstacle followed over frames."""


@node
def camera() -> Image:
    """Publish the next frame."""
    return Image()


@node
def odometry() -> Pose:
    """Publish the robot's pose."""
    return Pose()


@node
def undistort(image: Image) -> Image:
    """Remove the lens distortion."""
    return image


@node
def blur(image: Image) -> Image:
    """Smooth the frame."""
    return image


class Threshold(Node):
    """Keep the bright pixels; say so when there are any."""

    image = Input(Image)
    mask = Output(Mask, emits="maybe")  # ⊥ when nothing is bright enough
    found = Event(triggered_by="process")

    def process(self, image):
        return Mask()


class Tracker(Node):
    """Follow the detections over frames, in the robot's frame of reference."""

    mask = Input(Mask)
    pose = Input(Pose)
    track = Output(Track)
    lost = Event(triggered_by="process")

    def process(self, mask, pose):
        return Track()


@node
def follow(track: Track) -> None:
    """Steer towards the track."""


class Logger(Node):
    """Write down what happened; slots only, so it never delays the pipeline."""

    found = Slot()
    lost = Slot()


detect = Graph("detect", level="afg")
frame, mask, found = detect.add_input("frame", Image), detect.add_output("mask", Mask), \
    detect.add_event("found")
b, t = detect.add(blur, "blur"), detect.add(Threshold, "threshold")
detect.connect(frame, b.image)
detect.connect(b.out, t.image)
detect.connect(t.mask, mask)
detect.connect(t.found, found)

graph = Graph("pipeline", level="afg")
cam, odo = graph.add(camera, "camera"), graph.add(odometry, "odometry")
und, det = graph.add(undistort, "undistort"), graph.add(detect, "detect")
trk, fol = graph.add(Tracker, "track", active=True), graph.add(follow, "follow")
log = graph.add(Logger, "logger")
graph.connect(cam.out, und.image)
graph.connect(und.out, det.frame)
graph.connect(det.mask, trk.mask)
graph.connect(odo.out, trk.pose)
graph.connect(trk.track, fol.track, active=True)
graph.connect(det.found, log.found)
graph.connect(trk.lost, log.lost)
