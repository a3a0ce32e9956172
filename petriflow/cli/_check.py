"""``petriflow check FILE``: prove or refute properties of each net, saying how.

Deadlocks and 1-safety are decided by a portfolio under one budget
(:mod:`petriflow.check._portfolio`): structural proofs (siphons and traps, the state
equation; place invariants for 1-safety), a depth-first search, and the breadth-first
search (reduced by stubborn sets where that pays), which also shortens the trace of a
violation found depth-first.  ``--timeout`` bounds the whole command.  ``live`` is
liveness as Petri net theory means it (every transition can fire again from every
reachable marking): the siphon-trap proof for free-choice nets, then the terminal
components of the reachability graph.  ``no-dead-transitions`` asks only that each
transition can fire once: the siphon-trap proof, the reduced search with the cycle
proviso, then the full search.  Each answer says which method decided it and, where
several ran, how long each did.  Exit status: 0 every property holds, 1 one is violated, 3 one is
inconclusive and none violated, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

from petriflow.check import (
    Result,
    Stats,
    Verdict,
    check_deadlock,
    check_live,
    check_reversible,
    check_safe,
    find_dead_transitions,
)
from petriflow.check._budget import default_max_memory
from petriflow.check._stubborn import find_deadlock_por
from petriflow.check._traces import explain_marking, explain_trace
from petriflow.cli import EXIT_HOLDS, EXIT_INCONCLUSIVE, EXIT_VIOLATED
from petriflow.cli._args import FILE_HELP, positive_count, positive_seconds, timeout_share
from petriflow.cli._equiv import detail_lines, fsm_equivalence
from petriflow.cli._load import load_nets
from petriflow.cli._output import output_paths
from petriflow.errors import CheckError, ExportError
from petriflow.nets import Net

__all__ = ["register"]

PROPERTIES = ("deadlock", "safe", "live", "no-dead-transitions", "reversible", "fsm-equivalence")
DEFAULT_PROPERTIES = "deadlock,safe"


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``check`` sub-command."""
    parser = subparsers.add_parser(
        "check",
        help="prove deadlock freedom, 1-safety, liveness, reversibility of the nets in a file",
        description="Check properties of each graph (its compiled net) or net in FILE: "
        "structural proofs, depth-first, stubborn-set reduced and full searches under one "
        "budget. Exit status 0: all hold, "
        "1: one is violated, 3: one is inconclusive (a budget ran out), 2: bad input.",
    )
    parser.add_argument("file", metavar="FILE", help=FILE_HELP)
    parser.add_argument(
        "--property", default=DEFAULT_PROPERTIES, metavar="LIST",
        help=f"comma-separated properties among {', '.join(PROPERTIES)} (live: every "
        f"transition can always fire again, from every reachable marking; "
        f"no-dead-transitions: every transition can fire at least once); default: "
        f"{DEFAULT_PROPERTIES}",
    )
    parser.add_argument("--max-states", type=positive_count, default=None, metavar="N",
                        help="stop a search after N states (answer: inconclusive)")
    parser.add_argument("--timeout", type=positive_seconds, default=None, metavar="SECONDS",
                        help="stop the whole command after SECONDS (what is left: inconclusive)")
    parser.add_argument("--no-por", action="store_true",
                        help="skip the stubborn-set reduced search (fsm-equivalence: explore "
                        "the full state space)")
    parser.add_argument("--equivalence", choices=("branching", "weak", "trace"),
                        default="branching",
                        help="fsm-equivalence: the equivalence to prove (default: branching)")
    parser.add_argument("--no-structural", action="store_true",
                        help="skip the structural proofs (siphons and traps, invariants)")
    parser.add_argument("--no-symbolic", action="store_true",
                        help="deadlock, safe, live, no-dead-transitions, reversible: skip "
                        "the symbolic (BDD) search of 1-safe nets")
    parser.add_argument("--no-reduce", action="store_true",
                        help="deadlock, safe, no-dead-transitions: check the net as it is, "
                        "not first reduced by the structural rules that keep the answer "
                        "(agglomeration of sequential steps, constant places, dead parts, "
                        "duplicates)")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object per net and property instead of text")
    parser.add_argument("--prune", metavar="NODES", default=None,
                        help="graph files: force execution pruning on these nodes "
                        "(comma-separated ids) even where the analysis forbids it, to see "
                        "what dropping a ⊥ there does (figure 3.17)")
    parser.add_argument("--render-trace", metavar="OUT", default=None,
                        help="draw the marking a violation ends in (e.g. the dead marking) "
                        "into OUT (.svg, .pdf, .png, .dot)")
    parser.set_defaults(func=run)


def _properties(spec: str) -> list[str]:
    chosen = [p.strip() for p in spec.split(",") if p.strip()]
    unknown = [p for p in chosen if p not in PROPERTIES]
    if unknown or not chosen:
        raise CheckError(f"--property {spec!r}: unknown property {', '.join(unknown) or '(none)'}"
                         f"; choose from: {', '.join(PROPERTIES)}")
    return list(dict.fromkeys(chosen))


def _load(args: argparse.Namespace) -> list[tuple[str, Net]]:
    nodes = None
    if args.prune is not None:
        nodes = [k.strip() for k in args.prune.split(",") if k.strip()]
        if not nodes:
            raise CheckError(f"--prune {args.prune!r}: give the ids of the nodes to prune")
    if Path(args.file).suffix.lower() != ".py":
        if nodes is not None:
            raise CheckError(f"--prune applies to graph files (.py); {args.file!r} is not one")
        return load_nets(args.file)
    # The colour-level compilation load_nets gives a graph file, with the analysis
    # overridden on the --prune nodes (an unknown id is refused by compile_graph, naming
    # it).  The file is imported once: the fsm-equivalence check reads its FSMs from it.
    from petriflow.compile import compile_graph
    from petriflow.graph import load_graph_file

    args.graph_file = load_graph_file(args.file)
    forced: bool | dict[str, bool] = True if nodes is None else dict.fromkeys(nodes, True)
    return [(name, compile_graph(graph, colours=True, pruning=forced))
            for name, graph in args.graph_file.graphs]


#: Seconds of ``--timeout`` kept back from the checks for what follows the last one (the
#: explanation of a trace, the output): a search stops after the chunk in which its
#: time ran out, not at once.
_RESERVE_SHARE = 0.1
_RESERVE_MOST = 2.0


def _expired(args: argparse.Namespace, prop: str) -> Result | None:
    """An inconclusive answer when ``--timeout`` ran out before ``prop`` was checked."""
    deadline: float | None = getattr(args, "deadline", None)
    if deadline is None or time.monotonic() < deadline:
        return None
    return Result(prop, Verdict.INCONCLUSIVE,
                  reason=f"--timeout={args.timeout:g} s ran out before this check started")


def _found(name: str) -> Callable[[Result], None]:
    def report(result: Result) -> None:
        steps = len(result.trace) if result.trace is not None else 0
        method = _LABELS.get(result.stats.method, result.stats.method)
        print(f"petriflow check: {name}: {result.property} violated ({method} found a trace "
              f"of {steps} steps after {result.stats.states} states); searching "
              f"breadth-first for a shortest one", file=sys.stderr)

    return report


def _deadlock(net: Net, args: argparse.Namespace) -> Result:
    # One portfolio under the one budget: the structural proofs get slices of it too, so a
    # large net's z3 query cannot starve the searches (see petriflow.check._portfolio).
    return check_deadlock(net, por=not args.no_por, structural=not args.no_structural,
                          reduce=False if args.no_reduce else None, progress=False,
                          max_states=args.max_states, timeout=timeout_share(args),
                          on_found=_found(net.name), symbolic=not args.no_symbolic)


def _safe(net: Net, args: argparse.Namespace) -> Result:
    return check_safe(net, structural=not args.no_structural,
                      reduce=False if args.no_reduce else None, progress=False,
                      max_states=args.max_states, timeout=timeout_share(args),
                      symbolic=not args.no_symbolic)


def _live(net: Net, args: argparse.Namespace) -> Result:
    from petriflow.check.structural import prove_live  # z3: only when a proof is asked for

    if not args.no_structural:
        proof = prove_live(net)
        if proof is not None:
            return proof
    return check_live(net, progress=False, max_states=args.max_states,
                      timeout=timeout_share(args), symbolic=not args.no_symbolic)


def _no_dead_transitions(net: Net, args: argparse.Namespace) -> Result:
    from petriflow.check._portfolio import reduced_dead_transitions
    from petriflow.check.properties import _reduces, dead_symbolically
    from petriflow.check.structural import prove_live

    if not args.no_structural:
        proof = prove_live(net)  # a live transition is not dead
        if proof is not None:
            return proof

    def find(net: Net, timeout: float | None) -> Result:
        if not args.no_symbolic:
            answer, timeout = dead_symbolically(net, timeout, args.max_states)
            if answer is not None:
                return answer
        if not args.no_por:
            started = time.monotonic()
            # With the cycle proviso, the reduced graph sees every transition the full one
            # sees enabled; accepting every dead marking makes the search cover the whole
            # graph.
            reduced = find_deadlock_por(net, terminal=lambda m: True, proviso=True,
                                        max_states=args.max_states, timeout=timeout,
                                        max_memory=default_max_memory())
            if reduced.holds:
                seen = set(reduced.details["enabled"])  # type: ignore[call-overload]
                dead = [t.name for t in net.transitions if t.name not in seen]
                verdict = Verdict.VIOLATED if dead else Verdict.HOLDS
                return Result("no-dead-transitions", verdict, reduced.stats,
                              details={"dead": dead})
            if timeout is not None:
                timeout = max(timeout - (time.monotonic() - started), 1e-3)
        return find_dead_transitions(net, progress=False, max_states=args.max_states,
                                     timeout=timeout, reduce=False, symbolic=False)

    timeout = timeout_share(args)
    if not args.no_reduce and _reduces(net, None):
        answer = reduced_dead_transitions(net, find, timeout)
        if answer is not None:
            return answer
    return find(net, timeout)


def _reversible(net: Net, args: argparse.Namespace) -> Result:
    return check_reversible(net, progress=False, max_states=args.max_states,
                            timeout=timeout_share(args), symbolic=not args.no_symbolic)


_CHECKS: dict[str, Callable[[Net, argparse.Namespace], Result]] = {
    "deadlock": _deadlock,
    "safe": _safe,
    "live": _live,
    "no-dead-transitions": _no_dead_transitions,
    "reversible": _reversible,
    "fsm-equivalence": fsm_equivalence,
}


_LABELS = {"explicit": "full search", "explicit+por": "reduced search",
           "dfs": "depth-first search", "dfs+por": "reduced depth-first search",
           "symbolic": "symbolic search"}


def _how(stats: Stats) -> str:
    if stats.method.startswith("structural:"):
        return f"structural: {stats.method.split(':', 1)[1]}"
    reduced = stats.method.endswith("+reduced")
    search = "reduced search" if reduced else _LABELS.get(stats.method, stats.method)
    return f"{search}, {stats.states} states"


def _ran(result: Result) -> str:
    """The methods a portfolio ran, when more than one did: ``; ran <method> <s> <outcome>``."""
    if len(result.runs) < 2:
        return ""
    parts = [f"{_LABELS.get(r.method, r.method.removeprefix('structural:'))} "
             f"{r.seconds:.2f} s {r.outcome}" for r in result.runs]
    return "; ran " + ", ".join(parts)


def _human(name: str, prop: str, result: Result) -> list[str]:
    head = f"{name}: {prop:<10}"
    if result.verdict is Verdict.HOLDS:
        return [f"{head} holds  ({_how(result.stats)}{_ran(result)})"]
    if result.verdict is Verdict.INCONCLUSIVE:
        ran = _ran(result)
        return [f"{head} inconclusive: {result.stats.states} states, {result.reason}"
                f"{'  (' + ran[2:] + ')' if ran else ''}"]
    dead = result.details.get("dead")
    if result.trace is None:
        what = f"dead transitions {', '.join(map(str, dead))}" if isinstance(dead, list) else ""
        return [f"{head} violated{': ' + what if what else ''}  ({_how(result.stats)}"
                f"{_ran(result)})"]
    trace = result.trace
    place = result.details.get("place")
    extra = f": place {place} gets two tokens" if prop == "safe" and place else ""
    not_live = result.details.get("not_live")
    if prop == "live" and isinstance(not_live, list):
        shown = ", ".join(map(str, not_live[:4])) + (", ..." if len(not_live) > 4 else "")
        extra = f": then {shown} can never fire again"
    steps = f"{len(trace)} step" + ("" if len(trace) == 1 else "s")
    shorter = ("; a shorter trace may exist"
               if result.shortest is False or result.details.get("shortest") is False else "")
    lines = [f"{head} violated after {steps}{extra}  ({_how(result.stats)}{shorter}"
             f"{_ran(result)})"]
    lines += detail_lines(result, graph_follows=True)
    lines += [f"    {line}" for line in explain_trace(trace)]
    ending = "dead marking" if prop == "deadlock" else "final marking"
    lines.append(f"  {ending}:")
    lines += [f"    {line}" for line in explain_marking(trace.net, trace.final)]
    return lines


def _json(name: str, file: str, prop: str, result: Result) -> str:
    trace = result.trace
    record = {
        "net": name,
        "file": file,
        "property": prop,
        "verdict": result.verdict.value,
        "method": result.stats.method,
        "how": _how(result.stats),
        "reason": result.reason,
        "stats": {"states": result.stats.states, "edges": result.stats.edges,
                  "edges_counted": ("edges explored before the search stopped"
                                    if result.stats.stopped
                                    else "every edge of the states searched"),
                  "stopped": result.stats.stopped,
                  "seconds": round(result.stats.seconds, 6),
                  "peak_bytes": result.stats.peak_bytes},
        "trace": None if trace is None else list(trace.names),
        "explained": None if trace is None else explain_trace(trace),
        "final": None if trace is None else explain_marking(trace.net, trace.final),
        "details": result.details,
        "reduction": result.details.get("reduction"),
        "shortest": result.shortest,
        "methods": [{"method": r.method, "seconds": round(r.seconds, 6), "outcome": r.outcome,
                     "states": r.states} for r in result.runs],
    }
    return json.dumps(record, ensure_ascii=False, default=_jsonable)


def _jsonable(value: object) -> object:
    if isinstance(value, tuple | set | frozenset):
        return list(value)
    return str(value)


def _render(net: Net, name: str, result: Result, path: Path) -> None:
    from petriflow._display import trace_drawing
    from petriflow.nets.render import write_drawing

    if result.trace is None:
        raise AssertionError("only violations with a trace are rendered")
    # captioned, the elements the final marking leaves waiting in red
    written = write_drawing(trace_drawing(net, name, result), path)
    print(f"petriflow check: drew the final marking of net {name!r} into {written}",
          file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    """Check every chosen property of every net in ``args.file``; the exit status."""
    properties = _properties(args.property)
    if args.render_trace is not None:
        from petriflow.nets.render import DRAWING_SUFFIXES  # graphviz: only when drawing

        if not args.render_trace.lower().endswith(DRAWING_SUFFIXES):
            # refused before the search, which may take long, not after it
            raise ExportError(f"--render-trace {args.render_trace!r}: give a file ending in "
                              f"{', '.join(DRAWING_SUFFIXES)}")
    # --timeout bounds the whole command: every check gets what is left of it, less a
    # reserve for the explanation and output after the last one.
    args.deadline = None if args.timeout is None else (
        time.monotonic() + args.timeout - min(_RESERVE_MOST, _RESERVE_SHARE * args.timeout))
    nets = _load(args)
    outputs = ([None] * len(nets) if args.render_trace is None else
               output_paths(args.render_trace, [name for name, _ in nets], "--render-trace"))
    verdicts: set[Verdict] = set()
    args.checks_left = len(nets) * len(properties)
    for (name, net), out in zip(nets, outputs, strict=True):
        drawn = False
        for prop in properties:
            result = _expired(args, prop) or _CHECKS[prop](net, args)
            args.checks_left -= 1
            verdicts.add(result.verdict)
            if args.json:
                print(_json(name, args.file, prop, result))
            else:
                print("\n".join(_human(name, prop, result)))
            if out is not None and not drawn and result.violated and result.trace is not None:
                _render(net, name, result, out)
                drawn = True
        if out is not None and not drawn:
            print(f"petriflow check: net {name!r} has no violation with a trace to draw",
                  file=sys.stderr)
    if Verdict.VIOLATED in verdicts:
        return EXIT_VIOLATED
    if Verdict.INCONCLUSIVE in verdicts:
        return EXIT_INCONCLUSIVE
    return EXIT_HOLDS
