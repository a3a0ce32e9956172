"""``python -m petriflow.deploy FILE --part PART``: what each dora node of a deployment runs.

The parts map comes from ``--parts MAP.toml`` or from the ``PETRIFLOW_PARTS`` environment
variable (JSON) that ``petriflow deploy`` writes into the dataflow.  Exit status 0 when the
run ended by its duration, its steps, dora's stop or another part's end; 1 when a node of
this part failed or another part died or went silent (one line naming the part and the
connection); 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence

from petriflow.errors import PetriflowError, RunError


def main(argv: Sequence[str] | None = None) -> int:
    """Run one part inside ``dora run``; returns the exit status."""
    from petriflow.deploy._part import run_part
    from petriflow.deploy._partition import load_parts, partition
    from petriflow.graph import load_graph_file

    parser = argparse.ArgumentParser(prog="python -m petriflow.deploy")
    parser.add_argument("file")
    parser.add_argument("--part", required=True)
    parser.add_argument("--graph")
    parser.add_argument("--parts")
    parser.add_argument("--record")
    parser.add_argument("--duration", type=float)
    parser.add_argument("--steps", type=int)
    parser.add_argument("--answer-timeout", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    who = f"petriflow part {args.part!r}"
    try:
        graph = load_graph_file(args.file).graph(args.graph)
        if args.parts:
            parts = load_parts(args.parts)
        elif "PETRIFLOW_PARTS" in os.environ:
            parts = json.loads(os.environ["PETRIFLOW_PARTS"])
        else:
            print(f"{who}: error: no parts map (give --parts or PETRIFLOW_PARTS)",
                  file=sys.stderr)
            return 2
        split = partition(graph, parts)
    except PetriflowError as error:
        print(f"{who}: error: {error}", file=sys.stderr)
        return 2
    try:
        outcome = run_part(graph, split, args.part, record=args.record,
                           duration=args.duration, steps=args.steps,
                           answer_timeout=args.answer_timeout, seed=args.seed)
    except RunError as error:
        print(f"{who}: error: {error}", file=sys.stderr, flush=True)
        return 1
    print(f"{who}: ended ({outcome.reason}) after {outcome.firings} firings", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
