"""The ``petriflow`` command.

Each sub-command lives in a module of its own (``_info.py``, ``_render.py`` ...) that
defines ``register(subparsers)``; :func:`main` wires them and turns every petriflow error
into a one-line message with exit status 2, so CI logs show the cause, not a traceback.
Only the sub-command named on the command line is imported (all of them for the top-level
help or a mistyped name, none for ``--version``), so a command pays for what it uses.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from petriflow.errors import PetriflowError

__all__ = ["EXIT_BAD_INPUT", "EXIT_HOLDS", "EXIT_INCONCLUSIVE", "EXIT_VIOLATED", "main"]

EXIT_HOLDS = 0
EXIT_VIOLATED = 1
EXIT_BAD_INPUT = 2
EXIT_INCONCLUSIVE = 3

#: Sub-command modules, in the order ``petriflow --help`` lists them.
_COMMANDS: tuple[str, ...] = ("info", "render", "export", "check", "equiv", "run")


class _Version(argparse.Action):
    """``--version``: reads the package metadata only when asked (it is slow to load)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: object, option_string: str | None = None) -> None:
        from petriflow import __version__

        print(f"petriflow {__version__}")
        parser.exit()


def _commands(argv: Sequence[str]) -> Sequence[str]:
    """The sub-command modules ``argv`` needs registered to be parsed (and answered)."""
    if argv and argv[0] in _COMMANDS:
        return (argv[0],)
    if "--version" in argv and not {"-h", "--help"} & set(argv):
        return ()
    return _COMMANDS


def _parser(commands: Sequence[str] = _COMMANDS) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="petriflow",
        description="Compile robot dataflow graphs to Petri nets, prove them, render and run them.",
    )
    parser.add_argument("--version", action=_Version, nargs=0,
                        help="show program's version number and exit")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in commands:
        importlib.import_module(f"petriflow.cli._{name}").register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = _parser(_commands(argv))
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
