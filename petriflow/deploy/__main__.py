"""``python -m petriflow.deploy FILE --part PART``: what each dora node of a deployment runs.

The parts map comes from ``--parts MAP.toml`` or from the ``PETRIFLOW_PARTS`` environment
variable (JSON) that ``petriflow deploy`` writes into the dataflow.  The part that holds a
mission's simulation (:mod:`petriflow.deploy._mission`) runs until the mission is finished
or its time (``--duration``, default the mission's) is up; the mission's other parts end
with it.  Exit status 0 when the run ended by its duration, its steps, dora's stop,
another part's end or the end of the mission; 1 when a node of this part failed, another
part died or went silent (one line naming the part and the connection) or the mission
this part holds did not finish; 2 for bad input (``--sim-clock`` for more than one part
among it).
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
    from petriflow.deploy._mission import check_clock, mission_of, simulation_part
    from petriflow.deploy._part import run_part
    from petriflow.deploy._partition import load_parts, partition
    from petriflow.graph import load_graph_file
    from petriflow.runtime import SimClock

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
    parser.add_argument("--sim-clock", action="store_true")
    args = parser.parse_args(argv)
    who = f"petriflow part {args.part!r}"
    try:
        loaded = load_graph_file(args.file)
        graph = loaded.graph(args.graph)
        link, limit = mission_of(loaded.namespace, graph)
        if args.parts:
            parts = load_parts(args.parts)
        elif "PETRIFLOW_PARTS" in os.environ:
            parts = json.loads(os.environ["PETRIFLOW_PARTS"])
        else:
            print(f"{who}: error: no parts map (give --parts or PETRIFLOW_PARTS)",
                  file=sys.stderr)
            return 2
        split = partition(graph, parts)
        check_clock(split, args.sim_clock)
        # only the part with the mission's simulation sees it finish; the others follow
        # that part's end
        mission = None
        if link is not None and simulation_part(graph, split, link) == args.part:
            mission = link
    except PetriflowError as error:
        print(f"{who}: error: {error}", file=sys.stderr)
        return 2
    # in a mission the part with the simulation says when the run is over (the mission
    # finished, or its time is up); the others end with it, not on a clock of their own
    duration = args.duration
    if link is not None:
        duration = None if mission is None else (limit if duration is None else duration)
    try:
        outcome = run_part(graph, split, args.part, record=args.record,
                           duration=duration, steps=args.steps,
                           answer_timeout=args.answer_timeout, seed=args.seed,
                           clock=SimClock() if args.sim_clock else None, mission=mission)
    except RunError as error:
        print(f"{who}: error: {error}", file=sys.stderr, flush=True)
        return 1
    print(f"{who}: ended ({outcome.reason}) after {outcome.firings} firings; tokens sent "
          f"{outcome.sent}, received {outcome.received}; {len(outcome.incidents)} incidents",
          flush=True)
    for incident in outcome.incidents:
        print(f"  {incident}", flush=True)
    return 1 if outcome.finished is False else 0


if __name__ == "__main__":
    sys.exit(main())
