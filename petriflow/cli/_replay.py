"""``petriflow replay FILE RECORD...``: check run records against the graph file's net.

The graph (or the mission's graph, as ``petriflow run`` builds it) is compiled afresh and
the record re-fired on its net with the semantics of :func:`petriflow.nets.fire`
(:func:`petriflow.runtime.replay`): every firing must be enabled and every segment must end
in its recorded marking.  A streamed record (what ``petriflow run --record`` writes) is
checked chunk by chunk in bounded memory; a JSON record (``petriflow-record/1``) is loaded
whole.  ``--partial`` accepts a streamed record its run did not close (it crashed, or still
runs) and checks the whole chunks it holds.  Several records (the records of a deployment's
parts, ``petriflow deploy``) are first joined into one firing sequence of the net
(:func:`petriflow.deploy.join_records`); ``-o FILE`` writes the joined record.

Exit 0 when the record is a run of the net, 1 when it is not (the firing or marking at
fault is named), 2 when a record or the graph file cannot be read.  ``petriflow run``
never changes its graph, so one net serves every segment; a record of a run that changed
its graph (:meth:`petriflow.runtime.Runtime.change`) is replayed in Python against
:attr:`~petriflow.runtime.Runtime.nets`.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from petriflow.errors import RecordError, ReplayError
from petriflow.runtime import Record, RecordFile, load_record, open_record, replay, save_record
from petriflow.runtime._stream import is_streamed

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``replay`` sub-command."""
    parser = subparsers.add_parser(
        "replay",
        help="check run records (one, or a deployment's parts joined) against the net",
        description="Re-fire a run record (petriflow run --record) on the net of the graph "
        "file's graph with the token game alone; with several records (one per deployed "
        "part) join them into one firing sequence first. Exit 0 when every firing is "
        "enabled and every segment ends as recorded, 1 when not.",
    )
    parser.add_argument("file", metavar="FILE", help="the graph file (.py) that was run")
    parser.add_argument("records", metavar="RECORD", nargs="+",
                        help="the record petriflow run wrote, or each deployed part's record")
    parser.add_argument("--graph", metavar="NAME", help="which graph, when the file has several")
    parser.add_argument("--partial", action="store_true",
                        help="accept a streamed record that was not closed (its run crashed)")
    parser.add_argument("-o", "--output", metavar="FILE",
                        help="write the joined record (several records only)")
    parser.set_defaults(func=run)


def _read(path: str, partial: bool) -> Record | RecordFile:
    return open_record(path, partial=partial) if is_streamed(path) else load_record(path)


def run(args: argparse.Namespace) -> int:
    """Replay ``args.records`` on the net of ``args.file``'s graph; the exit status."""
    from petriflow.cli._run import _mission_of, _pick
    from petriflow.compile import compile_graph
    from petriflow.graph import load_graph_file

    parts = [_read(r, args.partial) for r in args.records]
    if args.output and len(parts) == 1:
        raise RecordError(f"-o {args.output}: there is one record, nothing to join; -o writes "
                          f"the record joined from several parts' records", file=args.output)
    loaded = load_graph_file(args.file)
    mission = _mission_of(loaded, args.file)
    graph = None
    if mission is not None:
        built, _ = mission.start(echo=None)
        if args.graph is None or args.graph == built.name:
            graph = built
    if graph is None:
        graph = _pick(args.file, loaded, args.graph)
    net = compile_graph(graph, colours=True)
    record: Record | RecordFile
    if len(parts) == 1:
        record = parts[0]
    else:
        from petriflow.deploy import join_records

        names = [Path(r).stem for r in args.records]
        if len(set(names)) < len(names):
            raise RecordError("two records have the same file name; each part's record is "
                              "named by its part", file=args.records[0])
        try:
            record = join_records(net, {
                name: part.to_record() if isinstance(part, RecordFile) else part
                for name, part in zip(names, parts, strict=True)})
        except ReplayError as error:
            print(f"petriflow replay: the parts' records are not one run of graph "
                  f"{graph.name!r}: {error}", file=sys.stderr)
            return 1
    heads = record.heads if isinstance(record, RecordFile) else record.segments
    firings = sum(h.firings if isinstance(h.firings, int) else len(h.firings) for h in heads)
    began = time.perf_counter()
    try:
        marking = replay(net, record)
    except ReplayError as error:
        print(f"petriflow replay: not a run of graph {graph.name!r}: {error}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - began
    if args.output:
        if not isinstance(record, Record):
            raise AssertionError("a joined record is a Record")
        save_record(record, args.output)
    cut = "" if not isinstance(record, RecordFile) or record.complete else \
        " (a record its run did not close: its end marking is not checked)"
    what = args.records[0] if len(parts) == 1 else f"{len(parts)} parts' records joined"
    rate = f", {firings / wall:,.0f} firings/s" if wall > 0 else ""
    print(f"{what}: {firings} firings in {len(heads)} segments replay on the net of "
          f"graph {graph.name!r} ({wall:.3f} s{rate}){cut}; "
          f"{len(marking.support())} places marked at the end")
    return 0
