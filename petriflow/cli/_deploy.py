"""``petriflow deploy FILE --parts MAP -o dataflow.yml``: a graph as a dora-rs dataflow.

Each part of the map (a TOML file of ``part = ["node", ...]``, or the graph file's
module-level ``parts``) becomes one dora node running petriflow's runtime over its share
of the graph's one compiled net (:mod:`petriflow.deploy`); ``dora run dataflow.yml`` runs
it.  ``--parts-template`` prints a starting map instead.  The split is checked before
anything is written: every place of the net must be taken by one part (a part holds whole
nodes; connections are cut at their buffers), and the nodes bound to a mission's simulation
must all be in one part (:mod:`petriflow.deploy._mission`).  The parts run on the wall
clock; ``--sim-clock`` is refused for more than one part, where it cannot hold.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from petriflow.cli._args import count, positive_seconds, seconds
from petriflow.errors import DeployError
from petriflow.graph import load_graph_file

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``deploy`` sub-command."""
    parser = subparsers.add_parser(
        "deploy",
        help="write a dora-rs dataflow that runs the graph's parts as processes",
        description="Write a dora-rs dataflow: one dora node per part, each running the "
        "runtime over its share of the graph's compiled net; connections between parts "
        "carry the net's tokens (message or ⊥ with its activity modifier forward, the "
        "notification back) on inputs of queue size 1 with backpressure.",
    )
    parser.add_argument("file", metavar="FILE", help="a graph file (.py)")
    parser.add_argument("--graph", metavar="NAME", help="which graph, when the file has several")
    parser.add_argument("--parts", metavar="MAP",
                        help="TOML file: part = [node ids] (default: the file's 'parts')")
    parser.add_argument("--parts-template", action="store_true",
                        help="print a starting parts map (every node in a part of its own)")
    parser.add_argument("-o", "--output", metavar="YAML", help="the dataflow file to write")
    parser.add_argument("--records", metavar="DIR", default="records",
                        help="where each part writes its record (relative to the dataflow's "
                        "folder when relative; default: records)")
    parser.add_argument("--duration", type=seconds, metavar="S",
                        help="each part ends after S seconds on its clock (for a mission: "
                        "the part with its simulation, default the mission's time; the "
                        "others end with it)")
    parser.add_argument("--steps", type=count, metavar="N",
                        help="a part ends after N firings of its own (the others follow)")
    parser.add_argument("--answer-timeout", type=positive_seconds, default=10.0, metavar="S",
                        help="a part silent this long counts as dead (default 10; must exceed "
                        "the longest handler)")
    parser.add_argument("--sim-clock", action="store_true",
                        help="simulated time; only for a deployment of one part (the clocks "
                        "of several parts cannot agree)")
    parser.add_argument("--python", metavar="EXE",
                        help="the Python each part runs (default: this one)")
    parser.add_argument("--env", action="append", default=[], metavar="KEY=VALUE",
                        help="an environment variable for every part (repeatable)")
    parser.set_defaults(func=deploy)


def deploy(args: argparse.Namespace) -> int:
    """Run ``petriflow deploy``."""
    from petriflow.deploy import dataflow_yaml, load_parts, partition, parts_template
    from petriflow.deploy._mission import check_clock, mission_of, simulation_part

    loaded = load_graph_file(args.file)
    graph = loaded.graph(args.graph)
    if args.parts_template:
        sys.stdout.write(parts_template(graph))
        return 0
    if args.output is None:
        raise DeployError("give the dataflow file to write with -o dataflow.yml (or "
                          "--parts-template for a starting parts map)")
    parts: Mapping[str, Any] | None
    if args.parts is not None:
        parts = load_parts(args.parts)
    else:
        parts = loaded.namespace.get("parts")
        if parts is None:
            raise DeployError(f"{args.file!r} has no module-level 'parts' map; give --parts "
                              f"MAP.toml (petriflow deploy {args.file} --parts-template "
                              f"prints one)")
    env: dict[str, str] = {}
    for item in args.env:
        key, eq, value = item.partition("=")
        if not eq or not key:
            raise DeployError(f"--env {item!r}: give KEY=VALUE")
        env[key] = value
    split = partition(graph, parts)
    check_clock(split, args.sim_clock)
    link, _ = mission_of(loaded.namespace, graph)
    home = None if link is None else simulation_part(graph, split, link)
    out = Path(args.output)
    records = Path(args.records)
    if not records.is_absolute():
        records = out.parent / records
    text = dataflow_yaml(split, args.file, graph=args.graph,
                         parts={p: list(ks) for p, ks in split.parts.items()},
                         base=out.parent, python=args.python, records=records,
                         duration=args.duration, steps=args.steps,
                         answer_timeout=args.answer_timeout, env=env,
                         sim_clock=args.sim_clock)
    out.write_text(text, encoding="utf-8")
    held = "" if home is None else f"; the mission's simulation is in part {home!r}"
    print(f"{out}: {len(split.parts)} parts, {len(split.links)} links "
          f"({len(split.links) // 2 or len(split.links)} connections cut{held}); run it "
          f"with dora run {out}")
    return 0
