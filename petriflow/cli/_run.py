"""``petriflow run FILE``: run a graph file's graph with the reference runtime.

The run ends after ``--steps`` firings, ``--duration`` seconds, when nothing can happen any
more, or on Ctrl-C; then a per-node profile table is printed.  ``--record FILE`` writes the
firing record (JSON) that :func:`petriflow.runtime.replay` checks.  A live progress line goes
to stderr when it is a terminal, or with ``--progress``.

Ctrl-C ends the run after the firing and handler under way (a second one interrupts a
handler that does not return), writes the record of what ran, prints the profile and exits
130, as shells expect of an interrupted command; a Ctrl-C while the record is written waits
until the file is whole.  Under ``--scheduler threaded`` the run ends at its duration even
while a handler is still running: it cannot be killed, so its node is named on stderr and
its thread is left to finish as the command exits.

**Missions.**  A graph file that declares a mission (:mod:`petriflow.robots.mission`) is
run until the mission is finished, or ``--duration`` (default: the mission's time) is up:
exit 0 when it finished, 1 when not; ``--graph`` naming another of the file's graphs runs
that graph instead, without building the mission.  ``--plot PNG`` draws the simulated world and the
robots' trajectories afterwards (:func:`petriflow.sim.plot_trajectory`); a graph without a
simulated world has nothing to draw (exit 2).  :func:`run_mission_main` is the same run for
a mission file run as a script (``python examples/person_following.py --plot run.png``).
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING

from petriflow.cli import EXIT_INTERRUPTED
from petriflow.cli._args import Parser, count, seconds
from petriflow.errors import ContractError, GraphFileError, NodeError, PetriflowError
from petriflow.graph import Graph, GraphFile, load_graph_file
from petriflow.runtime import RealClock, RunReport, Runtime, SimClock, save_record

if TYPE_CHECKING:
    from petriflow.robots import SimLink
    from petriflow.robots.mission import Mission

__all__ = ["register", "run_mission_main"]

#: The progress line is refreshed about this often (seconds of wall time).
_TICK = 0.25

#: A mission's run looks whether it is finished this often (seconds of the runtime's clock).
_MISSION_CHUNK = 0.5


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
    parser.add_argument("--record", metavar="FILE", help="write the firing record (JSON)")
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


def _mission_of(loaded: GraphFile, file: str) -> Mission | None:
    """The mission graph file ``file`` declares, if any."""
    if "MISSION" not in loaded.namespace and "MISSION_TIME" not in loaded.namespace:
        return None  # a plain graph: no need to import the simulator
    from petriflow.robots.mission import find_mission

    return find_mission(loaded.namespace, file)


def run(args: argparse.Namespace) -> int:
    """Run the graph (or the mission) of ``args.file``; the exit status."""
    loaded = load_graph_file(args.file)
    mission = _mission_of(loaded, args.file)
    if mission is not None:
        prepared = mission.prepared
        if args.graph is None or prepared is None or args.graph == prepared.name:
            graph, link = mission.start()
            if args.graph is None or args.graph == graph.name:
                return _execute(graph, args, link, mission.time)
    graph = _pick(args.file, loaded, args.graph)
    if args.plot:
        raise GraphFileError(f"--plot {args.plot}: graph {graph.name!r} of {args.file!r} drives "
                             f"no simulated world to draw; a mission file declares "
                             f"MISSION = Mission(build, time=SECONDS) with build(echo) "
                             f"returning (Graph, SimLink)",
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
                 on_error=args.on_error) as rt:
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
            if args.record:
                save_record(rt.record, args.record)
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
