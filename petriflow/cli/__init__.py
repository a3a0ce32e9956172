"""The ``petriflow`` command.

Each sub-command lives in a module of its own (``_info.py``, ``_render.py`` ...) that
defines ``register(subparsers)``; :func:`main` wires them and turns every petriflow error
into a one-line message with exit status 2, so CI logs show the cause, not a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from petriflow import __version__
from petriflow.errors import PetriflowError

__all__ = ["EXIT_BAD_INPUT", "EXIT_HOLDS", "EXIT_INCONCLUSIVE", "EXIT_VIOLATED", "main"]

EXIT_HOLDS = 0
EXIT_VIOLATED = 1
EXIT_BAD_INPUT = 2
EXIT_INCONCLUSIVE = 3

#: Sub-command modules, in the order ``petriflow --help`` lists them.
_COMMANDS: tuple[str, ...] = ("info", "render", "export", "check", "equiv", "run")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="petriflow",
        description="Compile robot dataflow graphs to Petri nets, prove them, render and run them.",
    )
    parser.add_argument("--version", action="version", version=f"petriflow {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _COMMANDS:
        importlib.import_module(f"petriflow.cli._{name}").register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args))
    except (PetriflowError, OSError) as error:
        print(f"petriflow {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"petriflow {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
