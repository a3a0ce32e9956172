"""``petriflow render FILE -o OUT``: draw each net of a file as SVG, PDF, PNG or DOT."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from petriflow.cli._load import load_nets
from petriflow.errors import ExportError
from petriflow.nets.render import render_to_file

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``render`` sub-command."""
    parser = subparsers.add_parser(
        "render",
        help="draw the nets in a file as SVG, PDF, PNG or Graphviz DOT",
        description="Draw each net in FILE in the dissertation's notation; the suffix of OUT "
        "picks the format (.svg, .pdf, .png need Graphviz's dot; .dot/.gv do not). A file "
        "with several nets writes OUT's stem, a dash and the net's name for each.",
    )
    parser.add_argument("file", metavar="FILE", help="a .pnml file")
    parser.add_argument("-o", "--output", metavar="OUT", required=True,
                        help="where to write: out.svg, out.pdf, out.png or out.dot")
    parser.add_argument("--enabled", action="store_true",
                        help="highlight the transitions the initial marking enables")
    parser.set_defaults(func=run)


def _outputs(out: Path, names: list[str]) -> list[Path]:
    if len(names) == 1:
        return [out]
    # Net names may hold '/', '[' or '⊥'; keep file names portable, and apart.
    safe = [re.sub(r"[^\w.-]+", "_", name, flags=re.ASCII) for name in names]
    paths = [out.with_name(f"{out.stem}-{name}{out.suffix}") for name in safe]
    if len(set(paths)) != len(paths):
        raise ExportError(f"the nets {', '.join(map(repr, names))} would share output files; "
                          f"rename them")
    return paths


def run(args: argparse.Namespace) -> int:
    """Write the drawing of every net in ``args.file``; exit status 0."""
    nets = load_nets(args.file)
    for (_, net), path in zip(nets, _outputs(Path(args.output), [n for n, _ in nets]),
                              strict=True):
        render_to_file(net, path, highlight_enabled=args.enabled)
        print(f"wrote {path}")
    return 0
