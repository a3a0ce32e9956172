"""``petriflow render FILE -o OUT``: draw each graph or net of a file as SVG, PDF, PNG or DOT.

A graph file (``.py``) is drawn in the dissertation's simplified graph notation; ``--net``
draws its compiled net instead.  A ``.pnml`` file is always a net.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from petriflow.cli._load import load_nets
from petriflow.errors import ExportError
from petriflow.nets.render import render_to_file, write_drawing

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
    parser.add_argument("file", metavar="FILE", help="a graph file (.py) or a .pnml file")
    parser.add_argument("--net", action="store_true",
                        help="for a graph file, draw the compiled Petri net, not the graph")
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
    """Write the drawing of every graph or net in ``args.file``; exit status 0."""
    if Path(args.file).suffix.lower() == ".py" and not args.net:
        from petriflow.graph import load_graphs
        from petriflow.graph.render import render

        graphs = load_graphs(args.file)
        # every graph is validated (and drawn) before the first file is written
        drawings = [render(graph) for _, graph in graphs]
        for drawing, path in zip(drawings, _outputs(Path(args.output), [n for n, _ in graphs]),
                                 strict=True):
            print(f"wrote {write_drawing(drawing, path)}")
        return 0
    nets = load_nets(args.file)
    for (_, net), path in zip(nets, _outputs(Path(args.output), [n for n, _ in nets]),
                              strict=True):
        render_to_file(net, path, highlight_enabled=args.enabled)
        print(f"wrote {path}")
    return 0
