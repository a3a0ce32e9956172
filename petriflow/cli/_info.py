"""``petriflow info FILE``: the size, initial tokens and structural classes of each net."""

from __future__ import annotations

import argparse
import json

from petriflow.cli._args import FILE_HELP
from petriflow.cli._load import load_nets
from petriflow.nets.structure import StructuralFacts, structural_facts

__all__ = ["register"]

#: The structural classes in the order the human output lists them, with their wording.
_CLASSES = (
    ("ordinary", "ordinary"),
    ("pure", "pure"),
    ("state_machine", "state machine"),
    ("marked_graph", "marked graph"),
    ("free_choice", "free choice"),
    ("extended_free_choice", "extended free choice"),
)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``info`` sub-command."""
    parser = subparsers.add_parser(
        "info",
        help="show the size and structural classes of the nets in a file",
        description="Show places, transitions, arcs, initial tokens and the structural classes "
        "(ordinary, pure, state machine, marked graph, free choice) of the net of each graph "
        "(or each net) in FILE.",
    )
    parser.add_argument("file", metavar="FILE", help=FILE_HELP)
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object per net instead of text")
    parser.set_defaults(func=run)


def _describe(name: str, facts: StructuralFacts) -> str:
    holds = [words for key, words in _CLASSES if getattr(facts, key)]
    fails = [words for key, words in _CLASSES if not getattr(facts, key)]
    lines = [
        f"net {name!r}",
        f"  places       {facts.places}",
        f"  transitions  {facts.transitions}",
        f"  arcs         {facts.arcs} (consume {facts.consume_arcs}, produce "
        f"{facts.produce_arcs}, read {facts.read_arcs}; largest weight {facts.max_weight})",
        f"  initial      {facts.initial_tokens} tokens on {facts.marked_places} places",
        f"  is           {', '.join(holds) or '-'}",
        f"  is not       {', '.join(fails) or '-'}",
    ]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Print the facts of every net in ``args.file``; exit status 0."""
    for name, net in load_nets(args.file):
        facts = structural_facts(net)
        if args.json:
            print(json.dumps({"name": name, "file": args.file, **facts.as_dict()},
                             ensure_ascii=False))
        else:
            print(_describe(name, facts))
    return 0
