"""Argument types of the sub-commands: numbers are refused where they are parsed.

Each function takes the text of one argument and returns its value, or raises
:class:`argparse.ArgumentTypeError` with a message saying what came and what is expected;
argparse turns that into ``petriflow COMMAND: error: argument --timeout: ...`` and exit
status 2 before the command starts.
"""

from __future__ import annotations

import argparse
import math
import threading
import time
from typing import NoReturn

__all__ = ["FILE_HELP", "Parser", "count", "positive_count", "positive_seconds", "seconds"]

#: What FILE is for every command that reads graphs or nets: graph files work everywhere.
FILE_HELP = ("a graph file (.py: its module-level graph, graphs or @graph_factory functions, "
             "each compiled to its net) or a .pnml net")

#: The longest wait petriflow asks of the system (``threading.TIMEOUT_MAX``, about 292
#: years on Linux): a longer one cannot be waited for, and is no budget anyway.
MAX_SECONDS = float(threading.TIMEOUT_MAX)


class Parser(argparse.ArgumentParser):
    """An argument parser whose refusals are one line, like every other error of the
    command (argparse's own print the usage first); exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _int(text: str, least: int, what: str) -> int:
    try:
        value = int(text, 10)
    except ValueError:
        value = None
    if value is None or value < least:
        raise argparse.ArgumentTypeError(f"{_shown(text)} is not {what}; give a whole "
                                         f"number >= {least}")
    return value


def _float(text: str, least: float, strict: bool, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    bound = f"> {least:g}" if strict else f">= {least:g}"
    if not (math.isfinite(value) and (value > least if strict else value >= least)
            and value <= MAX_SECONDS):
        raise argparse.ArgumentTypeError(f"{_shown(text)} is not {what}; give a finite number "
                                         f"{bound} and <= {MAX_SECONDS:.0f}")
    return value


def _shown(text: str) -> str:
    return repr(text) if len(text) <= 40 else f"{text[:30]!r}... ({len(text)} characters)"


def count(text: str) -> int:
    """A whole number ``>= 0`` (``--steps``, ``--max-tokens``).

    >>> count("12")
    12
    >>> count("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: '-1' is not a count; give a whole number >= 0
    """
    return _int(text, 0, "a count")


def positive_count(text: str) -> int:
    """A whole number ``>= 1`` (``--max-states``).

    >>> positive_count("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: '0' is not a number of states; give a whole number >= 1
    """
    return _int(text, 1, "a number of states")


def positive_seconds(text: str) -> float:
    """Seconds ``> 0``, finite (``--timeout``).

    >>> positive_seconds("2.5")
    2.5
    >>> positive_seconds("inf")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: 'inf' is not a number of seconds; give a finite number > 0 \
and <= 9223372036
    """
    return _float(text, 0.0, True, "a number of seconds")


def seconds(text: str) -> float:
    """Seconds ``>= 0``, finite (``--duration``).

    >>> seconds("0")
    0.0
    >>> seconds("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: 'nan' is not a number of seconds; give a finite number >= 0 \
and <= 9223372036
    """
    return _float(text, 0.0, False, "a number of seconds")


def timeout_share(args: argparse.Namespace) -> float | None:
    """This check's share of what is left of ``--timeout``, which bounds the whole command
    (``args.deadline``): an equal share with the checks still to come (``args.checks_left``,
    this one included), so the first cannot starve the others."""
    deadline: float | None = getattr(args, "deadline", None)
    if deadline is None:
        return None
    checks: int = max(1, getattr(args, "checks_left", 1))
    return max((deadline - time.monotonic()) / checks, 1e-3)
