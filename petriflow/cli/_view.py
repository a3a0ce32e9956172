"""``petriflow view FILE``: the graph, its proofs and its live run in the browser.

Serves the page of :mod:`petriflow.view` on ``127.0.0.1`` (``--host`` to listen
elsewhere, ``--port``; 0 picks a free one), prints its URL and opens a browser when there
is a display (``--no-open``: never, for a headless machine or a remote one reached through
an SSH tunnel).  Ctrl-C stops the server, the live run and every thread it started.  The
web stack is the ``view`` extra (``pip install 'petriflow[view]'``): without it the
command says so and exits 2.
"""

from __future__ import annotations

import argparse
import os
import sys

from petriflow.cli import EXIT_INTERRUPTED
from petriflow.errors import PetriflowError

__all__ = ["register"]


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is no port number; give 0..65535") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"port {port} is outside 0..65535")
    return port


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``view`` sub-command."""
    parser = subparsers.add_parser(
        "view",
        help="show a graph, step through its proofs and watch it run, in the browser",
        description="Serve a local web page of the graph FILE defines: the graph with its "
        "ports, contracts and parameters; check it and step through a violation's trace on "
        "the graph and the net; run it live (start, pause, step, stop, tap connections, set "
        "parameters); for a mission file, the simulated world. Ctrl-C stops it.",
    )
    parser.add_argument("file", metavar="FILE", help="a graph file (.py)")
    parser.add_argument("--graph", metavar="NAME", help="which graph, when the file has several")
    parser.add_argument("--host", default="127.0.0.1",
                        help="the address to listen on (default 127.0.0.1: this machine only)")
    parser.add_argument("--port", type=_port, default=8350,
                        help="the port to listen on (default 8350; 0: any free port)")
    parser.add_argument("--no-open", action="store_true",
                        help="do not open a browser (headless machines, SSH tunnels)")
    parser.add_argument("--prune", metavar="NODES", default="",
                        help="the proof view forces execution pruning on these nodes "
                        "(comma-separated ids), as petriflow check --prune does")
    parser.set_defaults(func=run)


def _has_display() -> bool:
    """Whether a browser opened here would show (no text-mode browser in a terminal)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def run(args: argparse.Namespace) -> int:
    """Serve the view of ``args.file`` until Ctrl-C; the exit status."""
    try:
        from petriflow.view import Session, ViewServer
    except ImportError as error:
        raise PetriflowError(f"petriflow view needs the web stack of the 'view' extra "
                             f"({error.name} is missing); pip install 'petriflow[view]'") from None
    prune = [k.strip() for k in args.prune.split(",") if k.strip()]
    session = Session(args.file, args.graph, prune)
    try:
        server = ViewServer(session, args.host, args.port)
    except BaseException:
        session.close()
        raise
    print(f"petriflow view: {session.graph.name!r} of {args.file} on {server.url} "
          f"(Ctrl-C stops it)", flush=True)
    if not args.no_open and _has_display():
        import webbrowser

        webbrowser.open(server.url)
    try:
        server.serve()
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    return 0
