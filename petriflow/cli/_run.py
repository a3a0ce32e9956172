"""``petriflow run FILE``: run a graph file's graph with the reference runtime.

The run ends after ``--steps`` firings, ``--duration`` seconds, when nothing can happen any
more, or on Ctrl-C; then a profile table is printed: per node and handler (``process`` and
each slot apart) its runs, their rate in Hz on the runtime's clock and their durations.
``--param node.name=value`` sets a parameter before the run (the text read as the
parameter's declared type, a value of another type refused with the ``param-type`` error)
and ``--rate node=Hz`` runs a source at a rate.  A node that raises stops the run: its own
traceback (its file and line) goes to stderr, the summary says ``failed``, exit status 1.
``--record FILE`` streams the firing record to FILE as the run goes
(``petriflow-record/2``, about a byte a firing, in bounded memory; a crash leaves the chunks
written up to a second before it), which ``petriflow replay`` and
:func:`petriflow.runtime.replay` check.  A live progress line goes
to stderr when it is a terminal, or with ``--progress``: firings, their rate, the time on
the runtime's clock and the real-time factor.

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
import ast
import contextlib
import math
import signal
import sys
import threading
import time
import traceback
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from petriflow.cli import EXIT_INTERRUPTED
from petriflow.cli._args import Parser, count, seconds
from petriflow.errors import ContractError, GraphFileError, NodeError, PetriflowError
from petriflow.graph import Graph, GraphFile, load_graph_file
from petriflow.runtime import RealClock, RunReport, Runtime, SimClock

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
    parser.add_argument("--param", action="append", default=[], type=_assignment,
                        metavar="NODE.NAME=VALUE",
                        help="set a parameter before the run (repeatable); VALUE is read as "
                        "the parameter's declared type (int, float, bool, str; a Python "
                        "literal otherwise), and refused when it does not conform")
    parser.add_argument("--rate", action="append", default=[], type=_rate, metavar="NODE=HZ",
                        help="run source NODE at HZ (repeatable), over its type's rate")
    parser.add_argument("--record", metavar="FILE",
                        help="stream the firing record to FILE as the run goes "
                             "(petriflow replay checks it)")
    parser.add_argument("--plot", metavar="PNG",
                        help="missions: draw the world and the robots' trajectories into "
                        "this PNG (or .svg) file")
    progress = parser.add_mutually_exclusive_group()
    progress.add_argument("--progress", action="store_true", default=None,
                          help="show the progress line even when stderr is no terminal")
    progress.add_argument("--no-progress", action="store_false", dest="progress")


def _assignment(text: str) -> tuple[str, str, str]:
    """``node.name=value`` as ``(node, name, value text)``; the node may be nested
    (``outer.inner.gain``: the last dot separates the parameter).

    >>> _assignment("planner.spacing=0.25")
    ('planner', 'spacing', '0.25')
    """
    target, equals, value = text.partition("=")
    node_id, dot, name = target.strip().rpartition(".")
    if not (equals and dot and node_id and name):
        raise argparse.ArgumentTypeError(f"{text!r} is not NODE.NAME=VALUE (e.g. "
                                         f"planner.spacing=0.25)")
    return node_id, name, value


def _rate(text: str) -> tuple[str, float]:
    """``node=Hz`` as ``(node, Hz)``, the rate a finite number > 0.

    >>> _rate("odom=20")
    ('odom', 20.0)
    """
    node_id, equals, hz = text.partition("=")
    try:
        value = float(hz)
    except ValueError:
        value = math.nan
    if not (equals and node_id.strip() and math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} is not NODE=HZ with a rate > 0 (e.g. "
                                         f"odom=20)")
    return node_id.strip(), value


def param_value(text: str, declared: Any) -> Any:
    """The value ``text`` stands for as a parameter declared ``declared``: ``int``,
    ``float``, ``str`` and ``bool`` (``true``/``false``, ``1``/``0``, ``yes``/``no``) are
    read as such, anything else as a Python literal (a string when it is none).  Text that
    is no value of the declared type stays what it reads as, for
    :meth:`~petriflow.graph.NodeSpec.check_param` to refuse with the type it wants.

    >>> param_value("3", int), param_value("0.5", float), param_value("no", bool)
    (3, 0.5, False)
    >>> param_value("(1, 2)", tuple), param_value("fast", float)
    ((1, 2), 'fast')
    """
    if declared is str:
        return text
    if declared is bool:
        word = text.strip().lower()
        if word in ("true", "1", "yes", "on"):
            return True
        if word in ("false", "0", "no", "off"):
            return False
        return text
    if declared in (int, float):
        with contextlib.suppress(ValueError):
            return declared(text)
    try:
        return ast.literal_eval(text.strip())
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        return text


def _set_params(rt: Runtime, graph: Graph, assignments: Sequence[tuple[str, str, str]]) -> None:
    """Apply ``--param`` before the run; one refused value ends the command (exit 2)."""
    for node_id, name, text in assignments:
        inst = graph.nodes.get(node_id)
        decl = None if inst is None else next(
            (p for p in inst.spec.params if p.name == name), None)
        value = param_value(text, Any if decl is None else decl.type)
        rt.set_param(node_id, name, value)  # refuses an unknown node, parameter or type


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


def _table(rt: Runtime, elapsed: float) -> str:
    """The profile: one row per node and handler (``process`` and each slot apart), with
    its runs per second of the run's clock (``elapsed`` seconds)."""
    rows = [("node", "handler", "runs", "Hz", "total ms", "mean ms", "max ms", "errors")]
    for k, p in rt.profile().items():
        handlers = sorted(p.handlers.values(), key=lambda h: (h.handler != "process",
                                                              h.handler))
        if not handlers:
            rows.append((k, "-", "0", "0", "0.00", "0.000", "0.000", str(p.errors)))
        for i, h in enumerate(handlers):
            hz = f"{h.count / elapsed:.1f}" if elapsed > 0 else "-"
            name = h.handler if h.handler == "process" else f"slot {h.handler}"
            rows.append((k if i == 0 else "", name, str(h.count), hz, f"{h.total * 1e3:.2f}",
                         f"{h.mean * 1e3:.3f}", f"{h.max * 1e3:.3f}",
                         str(p.errors) if i == 0 else ""))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.ljust(w) if i < 2 else c.rjust(w)
                               for i, (c, w) in enumerate(zip(r, widths, strict=True)))
                     for r in rows)


def _mission_of(loaded: GraphFile, file: str) -> Mission | None:
    """The mission graph file ``file`` declares, if any."""
    if "MISSION" not in loaded.namespace and "MISSION_TIME" not in loaded.namespace:
        return None  # a plain graph: no need to import the simulator
    from petriflow.robots.mission import find_mission

    return find_mission(loaded.namespace, file)


def _node_traceback(error: BaseException) -> str:
    """The traceback of the node code that raised ``error``'s cause, from the node's own
    frames on (the runtime's frames that called it say nothing of the node), or ``""``."""
    cause = error.__cause__
    if cause is None or cause.__traceback__ is None or isinstance(cause, KeyboardInterrupt):
        return ""
    runtime_dir = str(Path(__file__).resolve().parents[1] / "runtime")
    frames = traceback.extract_tb(cause.__traceback__)
    while len(frames) > 1 and frames[0].filename.startswith(runtime_dir):
        frames = traceback.StackSummary.from_list(frames[1:])
    return ("Traceback of the node (most recent call last):\n"
            + "".join(traceback.format_list(frames))
            + "".join(traceback.format_exception_only(type(cause), cause)))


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


def _progress(name: str, rt: Runtime, elapsed: float, began: float) -> str:
    """The progress line: firings, their rate, the time on the runtime's clock and how
    much faster than real time it passes (about 1 on the real clock)."""
    wall = max(time.perf_counter() - began, 1e-9)
    return (f"{name}: {rt.steps} firings, {rt.steps / wall:,.0f}/s, t = {elapsed:.1f} s "
            f"({elapsed / wall:.1f}x real time), {len(rt.incidents)} incidents")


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
                 on_error=args.on_error, rates=dict(args.rate),
                 record=args.record or False) as rt:
        _set_params(rt, graph, args.param)
        start = clock.now()
        end = None if duration is None else start + duration
        report: RunReport | None = None
        interrupted = failed = False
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
                    print(f"\r{_progress(graph.name, rt, clock.now() - start, began)}",
                          end="", file=sys.stderr, flush=True)
                if report.reason in ("dead", "stopped"):
                    break
        except (NodeError, ContractError) as error:
            print(f"{'' if not show else chr(10)}petriflow run: node failed: {error}",
                  file=sys.stderr)
            sys.stderr.write(_node_traceback(error))
            status, failed = 1, True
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
        if failed:
            reason = "failed"
        else:
            reason = "interrupted" if interrupted or report is None else report.reason
        ending = {"dead": "nothing could fire any more", "steps": "step limit reached",
                  "duration": "time is up", "error": "failed"}.get(reason, reason)
        if link is not None:
            ending = "the mission finished" if link.finished else f"mission unfinished: {ending}"
            status = status or (0 if link.finished else 1)
        elapsed = clock.now() - start
        simulated = f", {elapsed:.3f} s simulated" if args.sim_clock else ""
        print(f"graph {graph.name!r}: {rt.steps} firings in {wall:.3f} s{simulated} "
              f"({ending}); {len(rt.incidents)} incidents")
        for incident in rt.incidents:
            print(f"  {incident}")
        print(_table(rt, elapsed))
    if link is not None and args.plot:
        from petriflow.sim import plot_trajectory

        print(f"trajectory: {plot_trajectory(link.sim, args.plot)}")
    return status
