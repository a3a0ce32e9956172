"""``petriflow run FILE``: run a graph file's graph with the reference runtime.

The run ends after ``--steps`` firings, ``--duration`` seconds, when nothing can happen any
more, or on Ctrl-C; then a per-node profile table is printed.  ``--record FILE`` streams the
firing record to FILE as the run goes (``petriflow-record/2``, about a byte a firing, in
bounded memory; a crash leaves the chunks written up to a second before it), which
``petriflow replay`` and :func:`petriflow.runtime.replay` check.  A live progress line goes
to stderr when it is a terminal, or with ``--progress``.

Ctrl-C ends the run after the firing and handler under way (a second one interrupts a
handler that does not return), writes the record of what ran, prints the profile and exits
130, as shells expect of an interrupted command; a Ctrl-C while the record is written waits
until the file is whole.  Under ``--scheduler threaded`` the run ends at its duration even
while a handler is still running: it cannot be killed, so its node is named on stderr and
its thread is left to finish as the command exits.

**Missions.**  A graph file defines a mission when it has, at module level,

* ``MISSION_TIME``: the seconds (of the runtime's clock) the mission may take, and
* ``build(echo=...)``: a function returning a fresh ``(Graph, SimLink)``, the graph that
  drives the :class:`~petriflow.nodes.sim_nodes.SimLink`'s simulation; a node of it calls
  :meth:`~petriflow.nodes.sim_nodes.SimLink.finish` when the mission is over, and ``echo``
  receives the mission's progress lines.

Then ``petriflow run`` builds the mission (unless ``--graph`` names another of the file's
graphs) and runs it until it is finished, or ``--duration`` (default ``MISSION_TIME``) is
up: exit 0 when it finished, 1 when not.  ``--plot PNG`` draws the simulated world and the
robots' trajectories afterwards (:func:`petriflow.sim.plot_trajectory`); a graph without a
simulated world has nothing to draw (exit 2).  :func:`run_mission_main` is the same run for
a mission file run as a script (``python examples/person_following.py --plot run.png``).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from petriflow.cli import EXIT_INTERRUPTED
from petriflow.cli._args import Parser, count, seconds
from petriflow.errors import ContractError, GraphFileError, NodeError, PetriflowError
from petriflow.graph import Graph, GraphFile, load_graph_file
from petriflow.graph._load import run_user_code
from petriflow.runtime import RealClock, RunReport, Runtime, SimClock

if TYPE_CHECKING:
    from petriflow.nodes.sim_nodes import SimLink

__all__ = ["Mission", "find_mission", "register", "run_mission_main"]

#: The progress line is refreshed about this often (seconds of wall time).
_TICK = 0.25

#: A mission's run looks whether it is finished this often (seconds of the runtime's clock).
_MISSION_CHUNK = 0.5


@dataclass(frozen=True)
class Mission:
    """A graph file's mission: ``build(echo=...)`` makes a fresh ``(Graph, SimLink)``, and
    the mission may take ``time`` seconds (see the module docstring)."""

    build: Callable[..., tuple[Graph, SimLink]]
    time: float
    file: str = "<mission>"

    def start(self, echo: Callable[[str], None] | None = print) -> tuple[Graph, SimLink]:
        """A fresh graph and the link to its simulation, from ``build(echo=echo)``."""
        # imported here: the simulator is no concern of the commands that never run one
        from petriflow.nodes.sim_nodes import SimLink

        # as for a failing import of the file: one line naming the file, then the file's
        # own traceback
        built = run_user_code(Path(self.file).resolve(), self.file, "build(echo)",
                              f"{self.file!r}: build(echo) failed",
                              lambda: self.build(echo=echo))
        if not (isinstance(built, tuple) and len(built) == 2 and isinstance(built[0], Graph)
                and isinstance(built[1], SimLink)):
            raise GraphFileError(f"{self.file!r}: build(echo) returned {built!r:.80}; a mission's "
                                 f"build returns (Graph, SimLink)", file=self.file)
        return built[0], built[1]


def find_mission(namespace: Mapping[str, Any], file: str) -> Mission | None:
    """The mission the namespace of graph file ``file`` defines, or ``None`` without a
    module-level ``MISSION_TIME``.

    >>> find_mission({"graph": None}, "plain.py") is None
    True
    >>> find_mission({"MISSION_TIME": 20, "build": lambda echo=None: None}, "m.py").time
    20.0
    """
    if "MISSION_TIME" not in namespace:
        return None
    limit, build = namespace["MISSION_TIME"], namespace.get("build")
    if (not isinstance(limit, int | float) or isinstance(limit, bool) or not limit > 0
            or not math.isfinite(limit)):
        raise GraphFileError(f"{file!r}: MISSION_TIME is {limit!r}; give the seconds the "
                             f"mission may take (a number > 0)", file=file)
    if not callable(build):
        raise GraphFileError(f"{file!r} defines MISSION_TIME but no function build(echo) "
                             f"returning (Graph, SimLink); a mission needs both", file=file)
    return Mission(build, float(limit), file)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``run`` sub-command."""
    parser = subparsers.add_parser(
        "run",
        help="run a graph with the reference runtime",
        description="Run the graph a graph file defines: the token game of its compiled "
        "net, with the node code in between. Prints a per-node profile at the end.",
    )
    parser.add_argument("file", metavar="FILE", help="a graph file (.py)")
    parser.add_argument("--graph", metavar="NAME", help="which graph, when the file has several")
    _options(parser)
    parser.set_defaults(func=run)


def _options(parser: argparse.ArgumentParser) -> None:
    """The options of a run, shared by ``petriflow run`` and :func:`run_mission_main`."""
    parser.add_argument("--steps", type=count, metavar="N", help="stop after N firings")
    parser.add_argument("--duration", type=seconds, metavar="S", help="stop after S seconds")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sequential choice")
    parser.add_argument("--scheduler", choices=("sequential", "threaded"), default="sequential")
    parser.add_argument("--sim-clock", action="store_true",
                        help="simulated time (rated sources run as fast as possible)")
    parser.add_argument("--on-error", choices=("stop", "disable"), default="stop",
                        help="what a failing node does: stop the run or get disabled")
    parser.add_argument("--record", metavar="FILE",
                        help="stream the firing record to FILE as the run goes "
                             "(petriflow replay checks it)")
    parser.add_argument("--plot", metavar="PNG",
                        help="missions: draw the robots' trajectories into this PNG file")
    progress = parser.add_mutually_exclusive_group()
    progress.add_argument("--progress", action="store_true", default=None,
                          help="show the progress line even when stderr is no terminal")
    progress.add_argument("--no-progress", action="store_false", dest="progress")


def _pick(path: str, loaded: GraphFile, name: str | None) -> Graph:
    graphs = loaded.graphs
    if name is None:
        if len(graphs) > 1:
            raise PetriflowError(f"{path!r} defines {len(graphs)} graphs "
                                 f"({', '.join(n for n, _ in graphs)}); choose one with --graph")
        return graphs[0][1]
    for found, g in graphs:
        if found == name:
            return g
    raise PetriflowError(f"{path!r} defines no graph {name!r}; its graphs are: "
                         f"{', '.join(n for n, _ in graphs)}")


def _table(rt: Runtime) -> str:
    rows = [("node", "runs", "total ms", "mean ms", "max ms", "errors")]
    for k, p in rt.profile().items():
        rows.append((k, str(p.count), f"{p.total * 1e3:.2f}", f"{p.mean * 1e3:.3f}",
                     f"{p.max * 1e3:.3f}", str(p.errors)))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.ljust(w) if i == 0 else c.rjust(w)
                               for i, (c, w) in enumerate(zip(r, widths, strict=True)))
                     for r in rows)


def run(args: argparse.Namespace) -> int:
    """Run the graph (or the mission) of ``args.file``; the exit status."""
    loaded = load_graph_file(args.file)
    mission = find_mission(loaded.namespace, args.file)
    if mission is not None:
        graph, link = mission.start()
        if args.graph is None or args.graph == graph.name:
            return _execute(graph, args, link, mission.time)
    graph = _pick(args.file, loaded, args.graph)
    if args.plot:
        raise GraphFileError(f"--plot {args.plot}: graph {graph.name!r} of {args.file!r} drives "
                             f"no simulated world to draw; a mission file defines "
                             f"MISSION_TIME and build(echo) returning (Graph, SimLink)",
                             file=args.file)
    return _execute(graph, args, None, None)


def run_mission_main(mission: Mission, description: str = "",
                     argv: Sequence[str] | None = None) -> int:
    """Run ``mission`` as ``petriflow run FILE --sim-clock`` runs a mission file, taking the
    same options from ``argv`` (default: ``sys.argv[1:]``); the exit status.

    For a mission file run as a script, where ``FILE`` is the running module itself;
    ``description`` (its docstring) heads the ``--help`` text.
    """
    parser = Parser(description=description.strip().split("\n")[0] or None)
    _options(parser)
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:  # --help, or an argument refused
        return stop.code if isinstance(stop.code, int) else 2
    args.sim_clock = True
    try:
        graph, link = mission.start()
        return _execute(graph, args, link, mission.time)
    except (PetriflowError, OSError) as error:
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        return 2


@contextlib.contextmanager
def _holding_interrupts() -> Iterator[list[int]]:
    """Hold Ctrl-C back while the block runs (a record cut off half-written would not
    load); the list it gives collects the signals that came meanwhile."""
    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield caught
    finally:
        signal.signal(signal.SIGINT, previous)


def _execute(graph: Graph, args: argparse.Namespace, link: SimLink | None,
             limit: float | None) -> int:
    """Run ``graph``; with a mission's ``link``, until it is finished (``limit`` seconds by
    default).  Exit 0, 1 when a node failed and stopped the run or the mission did not
    finish, 130 when Ctrl-C ended it."""
    clock = SimClock() if args.sim_clock else RealClock()
    show = sys.stderr.isatty() if args.progress is None else args.progress
    duration = limit if args.duration is None else args.duration
    status = 0
    began = time.perf_counter()
    with Runtime(graph, scheduler=args.scheduler, seed=args.seed, clock=clock,
                 on_error=args.on_error, record=args.record or False) as rt:
        end = None if duration is None else clock.now() + duration
        report: RunReport | None = None
        interrupted = False
        try:
            while link is None or not link.finished:
                left = None if args.steps is None else args.steps - rt.steps
                if left == 0 or (end is not None and clock.now() >= end):
                    break
                chunk = None if end is None else end - clock.now()
                if show and not args.sim_clock:
                    chunk = _TICK if chunk is None else min(chunk, _TICK)
                if link is not None:
                    # finish() is noticed between runs: a mission runs in short pieces
                    chunk = _MISSION_CHUNK if chunk is None else min(chunk, _MISSION_CHUNK)
                report = rt.run(steps=left if not show else min(left or 20_000, 20_000),
                                duration=chunk)
                if show:
                    wall = time.perf_counter() - began
                    print(f"\r{graph.name}: {rt.steps} firings, {rt.steps / wall:,.0f}/s, "
                          f"{len(rt.incidents)} incidents", end="", file=sys.stderr,
                          flush=True)
                if report.reason in ("dead", "stopped"):
                    break
        except (NodeError, ContractError) as error:
            print(f"{'' if not show else chr(10)}petriflow run: node failed: {error}",
                  file=sys.stderr)
            status = 1
        except KeyboardInterrupt:
            print("\npetriflow run: interrupted", file=sys.stderr)
            interrupted = True
        with _holding_interrupts() as caught:
            if show:
                print(file=sys.stderr)
            rt.close()  # the record's last chunk and closing frame
        interrupted = interrupted or bool(caught)
        if interrupted:
            status = EXIT_INTERRUPTED
        wall = time.perf_counter() - began
        for k in () if report is None else report.running:
            print(f"petriflow run: node {k!r} was still running when the run ended; its "
                  f"handler cannot be stopped, so its thread is left to finish",
                  file=sys.stderr)
        reason = "interrupted" if interrupted or report is None else report.reason
        ending = {"dead": "nothing could fire any more", "steps": "step limit reached",
                  "duration": "time is up"}.get(reason, reason)
        if link is not None:
            ending = "the mission finished" if link.finished else f"mission unfinished: {ending}"
            status = status or (0 if link.finished else 1)
        print(f"graph {graph.name!r}: {rt.steps} firings in {wall:.3f} s "
              f"({ending}); {len(rt.incidents)} incidents")
        for incident in rt.incidents:
            print(f"  {incident}")
        print(_table(rt))
    if link is not None and args.plot:
        from petriflow.sim import plot_trajectory

        print(f"trajectory: {plot_trajectory(link.sim, args.plot)}")
    return status
