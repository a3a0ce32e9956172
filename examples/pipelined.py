"""The same camera chain plain and pipelined (SEMANTICS.md section 11).

``grab`` waits 20 ms for a frame (a driver waiting on hardware: ``time.sleep`` frees the
GIL), ``detect`` 20 ms for an accelerator, ``show`` 20 ms for a display.  Plain, a frame
passes all three before the camera may grab the next: 60 ms a frame.  Pipelined, the
camera grabs frame n+1 while ``detect`` works on frame n and ``show`` on frame n-1: 20 ms a
frame under the threaded scheduler, with frames in order and each connection holding one.

    petriflow check examples/pipelined.py --property deadlock,safe
    petriflow render examples/pipelined.py --net -o chain.svg   # chain-plain.svg, ...
    python examples/pipelined.py                                # frames/s, plain and pipelined
"""

import time

from petriflow import Graph, node

WAIT = 0.020


@node
def grab() -> int:
    time.sleep(WAIT)
    return 0


@node
def detect(frame: int) -> int:
    time.sleep(WAIT)
    return frame


@node
def show(mask: int) -> None:
    time.sleep(WAIT)


def chain(name: str, pipelined: bool) -> Graph:
    """``grab -> detect -> show``, every connection pipelined or none."""
    g = Graph(name, pipelined=pipelined)
    cam, det, out = g.add(grab, "grab"), g.add(detect, "detect"), g.add(show, "show")
    g.connect(cam.out, det.frame)
    g.connect(det.out, out.mask)
    return g


graphs = {"plain": chain("plain", False), "pipelined": chain("pipelined", True)}


def main() -> None:
    from petriflow.runtime import Runtime

    for name, g in graphs.items():
        rt = Runtime(g, scheduler="threaded", record=False)
        try:
            report = rt.run(duration=2.0)
            print(f"{name:10s} {rt.profile()['show'].count / report.wall:5.1f} frames/s")
        finally:
            rt.close()


if __name__ == "__main__":
    main()
