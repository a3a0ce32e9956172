"""``petriflow replay RECORD FILE``: check a run record against the graph file's net.

The graph (or the mission's graph, as ``petriflow run`` builds it) is compiled afresh and
the record re-fired on its net with the semantics of :func:`petriflow.nets.fire`
(:func:`petriflow.runtime.replay`): every firing must be enabled and every segment must end
in its recorded marking.  A streamed record (what ``petriflow run --record`` writes) is
checked chunk by chunk in bounded memory; a JSON record (``petriflow-record/1``) is loaded
whole.  ``--partial`` accepts a streamed record its run did not close (it crashed, or still
runs) and checks the whole chunks it holds.

Exit 0 when the record is a run of the net, 1 when it is not (the firing or marking at
fault is named), 2 when the record or the graph file cannot be read.  ``petriflow run``
never changes its graph, so one net serves every segment; a record of a run that changed
its graph (:meth:`petriflow.runtime.Runtime.change`) is replayed in Python against
:attr:`~petriflow.runtime.Runtime.nets`.
"""

from __future__ import annotations

import argparse
import sys
import time

from petriflow.errors import ReplayError
from petriflow.runtime import Record, RecordFile, load_record, open_record, replay
from petriflow.runtime._stream import is_streamed

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``replay`` sub-command."""
    parser = subparsers.add_parser(
        "replay",
        help="check a run record against a graph file's net",
        description="Re-fire a run record (petriflow run --record) on the net of the graph "
        "file's graph with the token game alone; exit 0 when every firing is enabled and "
        "every segment ends as recorded, 1 when not.",
    )
    parser.add_argument("record", metavar="RECORD", help="a record petriflow run wrote")
    parser.add_argument("file", metavar="FILE", help="the graph file (.py) that was run")
    parser.add_argument("--graph", metavar="NAME", help="which graph, when the file has several")
    parser.add_argument("--partial", action="store_true",
                        help="accept a streamed record that was not closed (its run crashed)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Replay ``args.record`` on the net of ``args.file``'s graph; the exit status."""
    from petriflow.cli._run import _pick, find_mission
    from petriflow.compile import compile_graph
    from petriflow.graph import load_graph_file

    record: Record | RecordFile = (open_record(args.record, partial=args.partial)
                                   if is_streamed(args.record) else load_record(args.record))
    loaded = load_graph_file(args.file)
    mission = find_mission(loaded.namespace, args.file)
    graph = None
    if mission is not None:
        built, _ = mission.start(echo=None)
        if args.graph is None or args.graph == built.name:
            graph = built
    if graph is None:
        graph = _pick(args.file, loaded, args.graph)
    net = compile_graph(graph, colours=True)
    heads = record.heads if isinstance(record, RecordFile) else record.segments
    firings = sum(h.firings if isinstance(h.firings, int) else len(h.firings) for h in heads)
    began = time.perf_counter()
    try:
        marking = replay(net, record)
    except ReplayError as error:
        print(f"petriflow replay: not a run of graph {graph.name!r}: {error}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - began
    cut = "" if not isinstance(record, RecordFile) or record.complete else \
        " (a record its run did not close: its end marking is not checked)"
    rate = f", {firings / wall:,.0f} firings/s" if wall > 0 else ""
    print(f"{args.record}: {firings} firings in {len(heads)} segments replay on the net of "
          f"graph {graph.name!r} ({wall:.3f} s{rate}){cut}; "
          f"{len(marking.support())} places marked at the end")
    return 0
