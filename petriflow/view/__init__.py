"""``petriflow view``: a graph in the browser, its proofs stepped through, its run live.

A local web page (Starlette and uvicorn, the ``view`` extra: ``pip install
'petriflow[view]'``; plain HTML, JavaScript and CSS, no build step) with three views of a
graph file and, for a mission file, a fourth:

- **graph**: the simplified drawing with a legend; click a node for its ports, contract
  and parameters, or a connection, and show the compiled net of either;
- **proof**: check deadlock freedom or 1-safety from the page (or open the output of
  ``petriflow check --json``) and step through the shortest trace forwards and
  backwards, the marking drawn on the graph (locks held, messages and notifications on
  connections) and on the net, the dead marking highlighted;
- **run**: start, pause, single-step and stop the runtime; nodes light up while they run
  and while they are active, rates and node times update live, a tapped connection shows
  its last messages, and parameters are widgets of their declared type that call
  :meth:`~petriflow.runtime.Runtime.set_param` (a value of the wrong type is refused
  with the runtime's error);
- **world** (missions): the simulated world with the robot, its laser and trajectory.

Nothing of it is imported by the other commands: the web stack loads with this package.

>>> from petriflow.view import Session, ViewServer
>>> server = ViewServer(Session("examples/figure_3_17.py"), port=0)
>>> server.url.startswith("http://127.0.0.1:")
True
>>> server.start(); server.stop()
"""

from petriflow.view._server import ViewServer, make_app
from petriflow.view._session import Session

__all__ = ["Session", "ViewServer", "make_app"]
