"""The ``petriflow`` command.

Each sub-command lives in a module of its own (``_info.py``, ``_render.py`` ...) that
defines ``register(subparsers)``; :func:`main` wires them and decides what every ending of
a command looks like, so CI logs show the cause, not a traceback.  Only the sub-command
named on the command line is imported (all of them for the top-level help or a mistyped
name, none for ``--version``), so a command pays for what it uses.  How a command ends:

* bad input (a petriflow error, a file that cannot be read, a refused argument): one line
  ``petriflow COMMAND: error: ...`` and exit status 2; a graph file whose own code raised
  adds that code's traceback, as Python prints it, after the line;
* a warning of petriflow's (wiring that can deadlock by its contracts alone): one line
  ``petriflow COMMAND: warning: ...``, and the command goes on;
* Ctrl-C: exit status 130; a closed output pipe (``| head``): 141, quietly;
* anything else is a bug of petriflow: an ``internal error`` line, the traceback and a
  request to report it, exit status 70 (``EX_SOFTWARE`` of BSD's ``sysexits.h``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
import warnings
from collections.abc import Callable, Sequence

from petriflow.cli._args import Parser
from petriflow.errors import GraphFileError, PetriflowError, PetriflowWarning

__all__ = ["EXIT_BAD_INPUT", "EXIT_BROKEN_PIPE", "EXIT_HOLDS", "EXIT_INCONCLUSIVE",
           "EXIT_INTERNAL_ERROR", "EXIT_INTERRUPTED", "EXIT_VIOLATED", "main"]

EXIT_HOLDS = 0
EXIT_VIOLATED = 1
EXIT_BAD_INPUT = 2
EXIT_INCONCLUSIVE = 3
EXIT_INTERNAL_ERROR = 70
EXIT_INTERRUPTED = 130
#: 128 + SIGPIPE, as a shell reports a command its pipe's reader left
EXIT_BROKEN_PIPE = 141

#: Sub-command modules, in the order ``petriflow --help`` lists them.
_COMMANDS: tuple[str, ...] = ("info", "render", "export", "check", "equiv", "run", "replay")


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
    parser = Parser(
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
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); returns the exit status.

    Nothing escapes: 0, 1 and 3 are the answers of ``check`` and ``equiv`` (holds,
    violated, inconclusive), 2 is bad input, 130 an interrupt, 70 a bug of petriflow.

    >>> main(["check", "--timeout", "inf", "net.pnml"])
    2
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = _parser(_commands(argv))
        try:
            args = parser.parse_args(argv)
        except SystemExit as stop:  # --help, --version, or an argument refused
            return stop.code if isinstance(stop.code, int) else EXIT_BAD_INPUT
        if args.command is None:
            parser.print_help(sys.stderr)
            return EXIT_BAD_INPUT
        return _command(args)
    except KeyboardInterrupt:
        print("petriflow: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _command(args: argparse.Namespace) -> int:
    command = f"petriflow {args.command}"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default", PetriflowWarning)
            warnings.showwarning = _warning_printer(command)
            return int(args.func(args))
    except BrokenPipeError:
        # the reader of the output went away (petriflow check ... | head): end quietly,
        # without the interpreter's complaint about flushing a closed stdout
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except GraphFileError as error:
        print(f"{command}: error: {error}", file=sys.stderr)
        if error.source_traceback:
            sys.stderr.write(error.source_traceback)
        return EXIT_BAD_INPUT
    except (PetriflowError, OSError) as error:
        # a note (the graph file's line that raised a GraphError) stays on the same line
        notes = "".join(f" ({note})" for note in getattr(error, "__notes__", ()))
        print(f"{command}: error: {error}{notes}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"{command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except MemoryError:
        print(f"{command}: cannot compute: ran out of memory; give a budget (--max-states, "
              f"--timeout) or more memory", file=sys.stderr)
        return EXIT_INCONCLUSIVE
    except SystemExit as stop:
        # petriflow itself never exits inside a command: the user's code (a node) did
        print(f"{command}: error: the graph's code exits (sys.exit({stop.code!r})) while the "
              f"command runs it", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception:
        from petriflow import __version__

        print(f"{command}: internal error (a bug of petriflow {__version__}):", file=sys.stderr)
        traceback.print_exc(file=sys.stderr)
        print(f"{command}: please report it, with the command line and its input files, at "
              f"the project's issue tracker", file=sys.stderr)
        return EXIT_INTERNAL_ERROR


def _warning_printer(command: str) -> Callable[..., None]:
    """A ``warnings.showwarning`` that prints petriflow's own warnings as one line of the
    command (the place in petriflow that raised one says nothing to the user) and every
    other warning as Python would."""
    shown = warnings.showwarning

    def show(message: Warning | str, category: type[Warning], *rest: object) -> None:
        if issubclass(category, PetriflowWarning):
            print(f"{command}: warning: {message}", file=sys.stderr)
        else:
            shown(message, category, *rest)  # type: ignore[arg-type]
    return show


if __name__ == "__main__":
    sys.exit(main())
