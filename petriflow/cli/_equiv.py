"""``petriflow equiv A.py:NAME B.py:NAME --map MAP``: do two models behave alike?

Each model is a graph of a graph file (``FILE:NAME``; a file with one graph needs no
name).  The mapping file says what is observed of each (``petriflow.equiv`` documents the
observation strings), as JSON or TOML::

    equivalence = "branching"          # optional: branching, weak or trace
    [labels.fetched]                   # one table per label
    a = "fsm:ctl.fetch->deliver"       # seen in model A (a string or a list of them)
    b = "activate:deliver"             # seen in model B

This module also answers ``petriflow check FILE --property fsm-equivalence``: an SDF+ or
HFG graph is checked against each FSM it has, an AFG against the FSM the file names for it
in a module-level dict ``fsms = {graph name: FSM}`` (or ``{name: (FSM, FsmMapping)}``).
Exit status as for ``check``: 0 equivalent, 1 not, 3 inconclusive, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import TYPE_CHECKING

from petriflow.check import Result, Verdict
from petriflow.cli import EXIT_HOLDS, EXIT_INCONCLUSIVE, EXIT_VIOLATED
from petriflow.cli._args import positive_count, positive_seconds, timeout_share
from petriflow.errors import CheckError

if TYPE_CHECKING:
    from petriflow.graph import Graph
    from petriflow.nets import Net

__all__ = ["detail_lines", "fsm_equivalence", "reduction_line", "register"]

FSM_PROPERTY = "fsm-equivalence"


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``equiv`` sub-command."""
    # The compiler and the equivalence checker load here, not when ``check`` imports
    # this module for its fsm-equivalence property.
    from petriflow.equiv import EQUIVALENCES

    parser = subparsers.add_parser(
        "equiv",
        help="prove two graphs equivalent under a mapping of what is observed of each",
        description="Compare graph A with graph B (each FILE:NAME, NAME optional when the "
        "file has one graph) through the observations of the mapping file (JSON or TOML). "
        "Exit status 0: equivalent, 1: not (with the distinguishing trace in both models' "
        "terms), 3: inconclusive (a budget ran out), 2: bad input.",
    )
    parser.add_argument("a", metavar="A", help="model A: FILE.py or FILE.py:NAME")
    parser.add_argument("b", metavar="B", help="model B: FILE.py or FILE.py:NAME")
    parser.add_argument("--map", required=True, metavar="MAPFILE",
                        help="the mapping file (.json or .toml)")
    parser.add_argument("--equivalence", choices=EQUIVALENCES, default=None,
                        help="overrides the mapping file's (default: branching)")
    parser.add_argument("--max-states", type=positive_count, default=None, metavar="N",
                        help="stop each exploration after N states (answer: inconclusive)")
    parser.add_argument("--timeout", type=positive_seconds, default=None, metavar="SECONDS",
                        help="stop the whole comparison after SECONDS (answer: inconclusive)")
    parser.add_argument("--no-reduce", "--no-por", dest="no_reduce", action="store_true",
                        help="explore the full state spaces instead of the reduced ones "
                        "(partial-order, then tau-confluence reduction)")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object instead of text")
    parser.set_defaults(func=run)


def _graph(spec: str) -> Graph:
    from petriflow.graph import load_graph_file

    path, colon, name = spec.rpartition(":")
    if not colon or not path.endswith(".py"):
        path, name = spec, ""
    file = load_graph_file(path)
    if not name and len(file.graphs) != 1:
        raise CheckError(f"{path!r} defines {len(file.graphs)} graphs; say which with "
                         f"{path}:NAME (one of: {', '.join(n for n, _ in file.graphs)})")
    return file.graph(name or None)


def detail_lines(result: Result, *, graph_follows: bool = False) -> list[str]:
    """The evidence of an equivalence answer in words: explanation and each model's run
    (``graph_follows``: the caller prints the graph's firings next, under a heading)."""
    lines = []
    explanation = result.details.get("explanation")
    if isinstance(explanation, str):
        lines.append(f"  {explanation}")
    for key, title in (("fsm_trace", "the FSM"), ("a_trace", "model A"),
                       ("b_trace", "model B")):
        steps = result.details.get(key)
        if isinstance(steps, list):
            lines.append(f"  {title}:")
            lines += [f"    {step}" for step in steps] or ["    (nothing)"]
    if graph_follows and "explanation" in result.details:
        lines.append("  the graph:")
    return lines


def reduction_line(name: str, reduction: object) -> str | None:
    """One line saying what the reduction of graph ``name``'s exploration did."""
    if not isinstance(reduction, dict):
        return None
    tried = reduction.get("tried") or []
    states = tried[-1]["states"] if tried else "?"
    head = (f"  {name}: {reduction['places']} places, {reduction['transitions']} "
            f"transitions; ")
    if reduction.get("method") == "tau-confluence":
        return (head + f"{reduction['confluent']} confluent internal transitions taken "
                f"eagerly, {reduction['explored_transitions']} explored: {states} markings "
                f"(tau-confluence, after the partial-order probe stopped at "
                f"{tried[0]['states']})")
    return head + f"{states} markings (partial-order reduction)"


def _short(value: object) -> str:
    """``repr(value)`` of a value of the user's file, cut to one readable piece."""
    try:
        shown = repr(value)
    except Exception:
        return "(which cannot be shown)"
    return shown if len(shown) <= 80 else f"{shown[:70]}... ({len(shown)} characters)"


def _jsonable(value: object) -> object:
    if isinstance(value, tuple | set | frozenset):
        return list(value)
    return str(value)


def run(args: argparse.Namespace) -> int:
    """Compare the two models; the exit status."""
    from petriflow.equiv import check_equivalent, load_mapping

    started = time.monotonic()  # --timeout bounds the whole command, loading included
    mapping, chosen = load_mapping(args.map)
    equivalence = args.equivalence or chosen or "branching"
    a, b = _graph(args.a), _graph(args.b)
    timeout = (None if args.timeout is None
               else max(args.timeout - (time.monotonic() - started), 1e-3))
    result = check_equivalent(a, b, mapping, equivalence=equivalence,
                              max_states=args.max_states, timeout=timeout,
                              reduce=not args.no_reduce)
    if args.json:
        record = {"a": args.a, "b": args.b, "map": args.map, "property": result.property,
                  "equivalence": equivalence, "verdict": result.verdict.value,
                  "reason": result.reason,
                  "stats": {"states": result.stats.states, "edges": result.stats.edges,
                            "seconds": round(result.stats.seconds, 6),
                            "peak_bytes": result.stats.peak_bytes},
                  "method": result.stats.method, "details": result.details}
        print(json.dumps(record, ensure_ascii=False, default=_jsonable))
    else:
        head = f"{a.name} ~ {b.name}: {equivalence} equivalence"
        reduction = result.details.get("reduction")
        told = ([line for side, graph in (("a", a), ("b", b))
                 if (line := reduction_line(graph.name, reduction.get(side)))]
                if isinstance(reduction, dict) else [])
        if result.holds:
            print(f"{head} holds  ({result.stats.states} states)")
        elif result.inconclusive:
            print(f"{head} inconclusive: {result.reason}")
        else:
            trace = result.details.get("trace")
            shown = "·".join(map(str, trace)) if isinstance(trace, tuple) else ""
            print(f"{head} violated after {shown or 'the start'}")
            told += detail_lines(result)
        if told:
            print("\n".join(told))
    return {Verdict.HOLDS: EXIT_HOLDS, Verdict.VIOLATED: EXIT_VIOLATED,
            Verdict.INCONCLUSIVE: EXIT_INCONCLUSIVE}[result.verdict]


def fsm_equivalence(net: Net, args: argparse.Namespace) -> Result:
    """``check --property fsm-equivalence`` for the graph compiled into ``net``."""
    from petriflow.compile import FsmMapping
    from petriflow.equiv import check_fsm_equivalence
    from petriflow.graph import FSM, load_graph_file

    if not args.file.endswith(".py"):
        raise CheckError(f"fsm-equivalence applies to graph files; {args.file!r} is a net")
    # the file ``check`` imported already (a mission builds once), or imported now
    file = getattr(args, "graph_file", None) or load_graph_file(args.file)
    graph = file.graph(net.name)
    # this check's share of the whole command's --timeout (the file's loading included)
    share = timeout_share(args)
    budget = {"max_states": args.max_states, "timeout": share,
              "equivalence": args.equivalence,
              "reduce": not (args.no_por or getattr(args, "no_reduce", False))}
    if graph.fsms:
        # one deadline for all the graph's machines
        deadline = None if share is None else time.monotonic() + share
        results = []
        for f in graph.fsms.values():
            if deadline is not None:
                budget["timeout"] = max(deadline - time.monotonic(), 1e-3)
            results.append(check_fsm_equivalence(f, graph, **budget))
        for verdict in (Verdict.VIOLATED, Verdict.INCONCLUSIVE):
            worst = next((r for r in results if r.verdict is verdict), None)
            if worst is not None:
                return worst
        return results[0]
    entry = file.fsms.get(graph.name)
    if entry is None:
        raise CheckError(f"graph {graph.name!r} names no FSM: give an SDF+ graph its FSM "
                         f"(graph.fsm(...)), or name the FSM an AFG implements in the file's "
                         f"fsms = {{{graph.name!r}: fsm}}")
    fsm, mapping = entry if isinstance(entry, tuple) and len(entry) == 2 else (entry, None)
    if not isinstance(fsm, FSM) or not (mapping is None or isinstance(mapping, FsmMapping)):
        raise CheckError(f"fsms[{graph.name!r}] must be an FSM or (FSM, FsmMapping); got "
                         f"{type(entry).__name__} {_short(entry)}")
    return check_fsm_equivalence(fsm, graph, mapping, **budget)
