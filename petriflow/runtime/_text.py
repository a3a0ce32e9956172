"""Describing values and exceptions of user code in messages, whatever they are.

Node code can hand the runtime anything: an exception whose ``__str__`` raises, a value
whose ``__repr__`` raises or recurses, a list of a million elements.  A message about such a
thing must still be written, so the runtime never calls ``str``/``repr`` on user objects
directly but through these two functions, which cannot raise and stay short.
"""

from __future__ import annotations

import builtins
import reprlib

__all__ = ["describe", "describe_error"]

class _Repr(reprlib.Repr):
    """reprlib's bounded repr, saying ``<unprintable T>`` where an object's repr raises."""

    def repr_instance(self, x: object, level: int) -> str:
        try:
            text = builtins.repr(x)
        except Exception:  # user code may raise anything from __repr__
            return f"<unprintable {type(x).__name__}>"
        if not isinstance(text, str):
            return f"<unprintable {type(x).__name__}>"
        if len(text) > self.maxother:
            half = (self.maxother - 3) // 2
            text = text[:half] + "..." + text[len(text) - half:]
        return text


_REPR = _Repr()
_REPR.maxlevel = 3
_REPR.maxstring = 60
_REPR.maxother = 60
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = _REPR.maxfrozenset = 6

#: the longest exception text a message quotes
_MAX_ERROR_TEXT = 500


def describe(value: object) -> str:
    """A short ``repr`` of ``value``; ``<unprintable T>`` when its ``repr`` raises.

    >>> describe("loud"), describe(list(range(100)))
    ("'loud'", '[0, 1, 2, 3, 4, 5, ...]')
    >>> class Shy:
    ...     def __repr__(self):
    ...         raise RuntimeError("no")
    >>> describe(Shy())
    '<unprintable Shy>'
    """
    try:
        return _REPR.repr(value)
    except Exception:  # a container of user objects may raise while read
        return f"<unprintable {type(value).__name__}>"


def describe_error(error: BaseException) -> str:
    """``Type: text`` of an exception, ``Type: <unprintable>`` when its ``__str__`` raises.

    >>> describe_error(ZeroDivisionError("boom"))
    'ZeroDivisionError: boom'
    >>> class Mute(Exception):
    ...     def __str__(self):
    ...         raise ValueError
    >>> describe_error(Mute())
    'Mute: <unprintable>'
    """
    name = type(error).__name__
    try:
        text = str(error)
    except Exception:  # user code may raise anything from __str__
        return f"{name}: <unprintable>"
    if len(text) > _MAX_ERROR_TEXT:
        text = text[:_MAX_ERROR_TEXT] + "..."
    return f"{name}: {text}" if text else name
