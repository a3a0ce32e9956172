"""``petriflow replay FILE RECORD...``: check records against the graph's net.

One record is replayed as it is; several (the records of a deployment's parts) are first
joined into one firing sequence of the net (:func:`petriflow.deploy.join_records`), then
replayed.  Exit 0 when the record is a run of the net, 2 when it is not (the error names
the step and the transition), ``-o FILE`` writes the joined record.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from petriflow.graph import load_graph_file

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``replay`` sub-command."""
    parser = subparsers.add_parser(
        "replay",
        help="check run records (one, or a deployment's parts joined) against the net",
        description="Replay a run record against the graph's compiled net; with several "
        "records (one per deployed part), join them into one firing sequence first.",
    )
    parser.add_argument("file", metavar="FILE", help="the graph file the run ran")
    parser.add_argument("records", metavar="RECORD", nargs="+", help="record files")
    parser.add_argument("--graph", metavar="NAME", help="which graph, when the file has several")
    parser.add_argument("-o", "--output", metavar="FILE", help="write the joined record")
    parser.set_defaults(func=replay_command)


def replay_command(args: argparse.Namespace) -> int:
    """Run ``petriflow replay``."""
    from petriflow.compile import compile_graph
    from petriflow.runtime import load_record, replay, save_record

    graph = load_graph_file(args.file).graph(args.graph)
    net = compile_graph(graph, colours=True)
    records = {Path(r).stem: load_record(r) for r in args.records}
    if len(records) < len(args.records):
        raise ValueError("two records have the same file name; each part's record is "
                         "named by its part")
    if len(records) == 1:
        record = next(iter(records.values()))
    else:
        from petriflow.deploy import join_records

        record = join_records(net, records)
    marking = replay(net, record)
    if args.output:
        save_record(record, args.output)
    what = "record" if len(records) == 1 else f"{len(records)} parts' records joined"
    print(f"{graph.name}: {what}: {len(record.firings)} firings replay; end marking has "
          f"{sum(marking)} tokens")
    return 0
