"""``petriflow export FILE (--pnml|--promela) -o OUT``: write each net of a file for other tools."""

from __future__ import annotations

import argparse
import sys

from petriflow.cli._args import FILE_HELP, count
from petriflow.cli._load import load_nets
from petriflow.cli._output import output_paths
from petriflow.errors import ExportError
from petriflow.nets import Net
from petriflow.nets.pnml import to_pnml
from petriflow.nets.promela import to_promela

__all__ = ["register"]

def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``export`` sub-command."""
    parser = subparsers.add_parser(
        "export",
        help="write the nets in a file as PNML (LoLA, TAPAAL, ITS-Tools) or Promela (spin)",
        description="Write the net of each graph (or each net) in FILE as PNML or as a "
        "Promela model for spin. OUT '-' writes to standard output. A file with several nets "
        "writes OUT's stem, a dash and "
        "the net's name for each.",
    )
    parser.add_argument("file", metavar="FILE", help=FILE_HELP)
    formats = parser.add_mutually_exclusive_group(required=True)
    formats.add_argument("--pnml", dest="format", action="store_const", const="pnml",
                         help="write PNML (P/T net; petriflow's data in a toolspecific element)")
    formats.add_argument("--promela", dest="format", action="store_const", const="promela",
                         help="write a Promela model: one d_step per transition")
    parser.add_argument("-o", "--output", metavar="OUT", required=True,
                        help="where to write, or '-' for standard output")
    parser.add_argument("--max-tokens", type=count, metavar="N",
                        help="Promela: the largest count a place needs (picks byte, short or "
                        "int; default: the largest initial count)")
    parser.set_defaults(func=run)


def _text(net: Net, args: argparse.Namespace) -> str:
    if args.format == "pnml":
        return to_pnml(net)
    return to_promela(net, max_tokens=args.max_tokens)


def run(args: argparse.Namespace) -> int:
    """Write every net of ``args.file`` in the chosen format; exit status 0."""
    nets = load_nets(args.file)
    if args.output == "-":
        if len(nets) != 1:
            names = ", ".join(repr(n) for n, _ in nets)
            raise ExportError(f"{args.file} holds {len(nets)} nets ({names}); standard output "
                              f"takes one, so give -o a file name")
        sys.stdout.write(_text(nets[0][1], args))
        return 0
    texts = [_text(net, args) for _, net in nets]
    for text, path in zip(texts, output_paths(args.output, [n for n, _ in nets]), strict=True):
        path.write_text(text, encoding="utf-8")
        print(f"wrote {path}")
    return 0
