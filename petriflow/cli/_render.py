"""``petriflow render FILE -o OUT``: draw each graph or net of a file as SVG, PDF, PNG or DOT.

A graph file (``.py``) is drawn in the dissertation's graph notation, with each node's
ports and a legend (``--simple``: the simplified notation of its figures); ``--net`` draws
its compiled net instead, with a key to its colours.  A ``.pnml`` file is always a net.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from petriflow.cli._args import FILE_HELP
from petriflow.cli._load import load_nets
from petriflow.cli._output import output_paths
from petriflow.nets.render import drawing_data
from petriflow.nets.render import render as render_net

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``render`` sub-command."""
    parser = subparsers.add_parser(
        "render",
        help="draw the graphs or nets in a file as SVG, PDF, PNG or Graphviz DOT",
        description="Draw each graph in FILE in the dissertation's notation, each node with "
        "its ports, parameters and rate, and a legend (--net: the compiled net, with a key to "
        "its colours; a .pnml file is always a net); the suffix of OUT picks the format "
        "(.svg, .pdf, .png need Graphviz's dot; .dot/.gv do not). A file "
        "with several nets writes OUT's stem, a dash and the net's name for each.",
    )
    parser.add_argument("file", metavar="FILE", help=FILE_HELP)
    parser.add_argument("--net", action="store_true",
                        help="for a graph file, draw the compiled Petri net, not the graph")
    parser.add_argument("-o", "--output", metavar="OUT", required=True,
                        help="where to write: out.svg, out.pdf, out.png or out.dot")
    parser.add_argument("--simple", action="store_true",
                        help="graph files: the simplified notation of the dissertation's figures "
                        "(no ports, parallel connections one arc)")
    parser.add_argument("--no-legend", action="store_false", dest="legend",
                        help="leave out the legend (graphs) or key (nets)")
    parser.add_argument("--enabled", action="store_true",
                        help="highlight the transitions the initial marking enables")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the drawing of every graph or net in ``args.file``; exit status 0."""
    if Path(args.file).suffix.lower() == ".py" and not args.net:
        from petriflow.graph import load_graphs
        from petriflow.graph.render import render

        named = [(name, render(graph, ports=not args.simple, legend=args.legend))
                 for name, graph in load_graphs(args.file)]
    else:
        named = [(name, render_net(net, highlight_enabled=args.enabled, key=args.legend))
                 for name, net in load_nets(args.file)]
    paths = output_paths(args.output, [name for name, _ in named])
    # every drawing is made before the first is written: a failing one writes nothing
    data = [drawing_data(drawing, path) for (_, drawing), path in zip(named, paths, strict=True)]
    for blob, path in zip(data, paths, strict=True):
        path.write_bytes(blob)
        print(f"wrote {path}")
    return 0
