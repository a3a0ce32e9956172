"""``petriflow run FILE``: run a graph file's graph with the reference runtime.

The run ends after ``--steps`` firings, ``--duration`` seconds, when nothing can happen any
more, or on Ctrl-C; then a per-node profile table is printed.  ``--record FILE`` writes the
firing record (JSON) that :func:`petriflow.runtime.replay` checks.  A live progress line goes
to stderr when it is a terminal, or with ``--progress``.
"""

from __future__ import annotations

import argparse
import sys
import time

from petriflow.errors import ContractError, NodeError, PetriflowError
from petriflow.graph import Graph, load_graphs
from petriflow.runtime import RealClock, RunReport, Runtime, SimClock, save_record

__all__ = ["register"]

#: The progress line is refreshed about this often (seconds of wall time).
_TICK = 0.25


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
    parser.add_argument("--steps", type=int, metavar="N", help="stop after N firings")
    parser.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sequential choice")
    parser.add_argument("--scheduler", choices=("sequential", "threaded"), default="sequential")
    parser.add_argument("--sim-clock", action="store_true",
                        help="simulated time (rated sources run as fast as possible)")
    parser.add_argument("--on-error", choices=("stop", "disable"), default="stop",
                        help="what a failing node does: stop the run or get disabled")
    parser.add_argument("--record", metavar="FILE", help="write the firing record (JSON)")
    progress = parser.add_mutually_exclusive_group()
    progress.add_argument("--progress", action="store_true", default=None,
                          help="show the progress line even when stderr is no terminal")
    progress.add_argument("--no-progress", action="store_false", dest="progress")
    parser.set_defaults(func=run)


def _pick(path: str, name: str | None) -> Graph:
    graphs = load_graphs(path)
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
    """Run the graph; exit 0, or 1 when a node failed and stopped the run."""
    if args.steps is not None and args.steps < 0:
        raise PetriflowError(f"--steps {args.steps}: give a count >= 0")
    if args.duration is not None and not args.duration >= 0:
        raise PetriflowError(f"--duration {args.duration}: give seconds >= 0")
    graph = _pick(args.file, args.graph)
    clock = SimClock() if args.sim_clock else RealClock()
    show = sys.stderr.isatty() if args.progress is None else args.progress
    status = 0
    began = time.perf_counter()
    with Runtime(graph, scheduler=args.scheduler, seed=args.seed, clock=clock,
                 on_error=args.on_error) as rt:
        end = None if args.duration is None else clock.now() + args.duration
        report: RunReport | None = None
        try:
            while True:
                left = None if args.steps is None else args.steps - rt.steps
                if left == 0 or (end is not None and clock.now() >= end):
                    break
                chunk = None if end is None else end - clock.now()
                if show and not args.sim_clock:
                    chunk = _TICK if chunk is None else min(chunk, _TICK)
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
        if show:
            print(file=sys.stderr)
        if args.record:
            save_record(rt.record, args.record)
        wall = time.perf_counter() - began
        reason = "interrupted" if report is None else report.reason
        ending = {"dead": "nothing could fire any more", "steps": "step limit reached",
                  "duration": "time is up"}.get(reason, reason)
        print(f"graph {graph.name!r}: {rt.steps} firings in {wall:.3f} s "
              f"({ending}); {len(rt.incidents)} incidents")
        for incident in rt.incidents:
            print(f"  {incident}")
        print(_table(rt))
    return status
