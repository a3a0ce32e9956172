"""Port message types and the one compatibility rule connections are checked by.

The lattice is small on purpose: ``typing.Any`` is the top and matches everything (in both
directions, so untyped ports connect to typed ones); Python classes match by subclassing
(a ``Pose`` output feeds an ``object`` input, not the reverse); a ``Union`` target accepts
any of its members; parametrised generics (``list[Pose]``) match when their origins match
by subclassing and their arguments match pairwise.  Anything else matches only itself.
"""

from __future__ import annotations

import functools
import numbers
import types
import typing
from typing import Any

__all__ = ["conforms", "is_compatible", "type_name"]

#: Python's numeric tower as PEP 484 reads it, so that numpy scalars count as numbers.
_NUMERIC: dict[object, type] = {int: numbers.Integral, float: numbers.Real,
                                complex: numbers.Complex}


def type_name(tp: object) -> str:
    """How a message type reads in messages and reprs: ``Pose``, ``list[Pose]``, ``Any``.

    >>> type_name(int), type_name(list[int]), type_name(Any)
    ('int', 'list[int]', 'Any')
    """
    if tp is Any:
        return "Any"
    if isinstance(tp, type) and not typing.get_args(tp):
        return tp.__qualname__
    return repr(tp).replace("typing.", "")


def _union_members(tp: object) -> tuple[object, ...] | None:
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return typing.get_args(tp)
    return None


def is_compatible(source: object, target: object) -> bool:
    """Whether messages of type ``source`` may flow into a port of type ``target``.

    >>> is_compatible(bool, int), is_compatible(int, bool), is_compatible(int, Any)
    (True, False, True)
    >>> is_compatible(list[bool], list[int]), is_compatible(int, int | str)
    (True, True)
    """
    if source is Any or target is Any:
        return True
    members = _union_members(source)
    if members is not None:
        return all(is_compatible(m, target) for m in members)
    members = _union_members(target)
    if members is not None:
        return any(is_compatible(source, m) for m in members)
    s_origin, t_origin = typing.get_origin(source), typing.get_origin(target)
    if s_origin is not None or t_origin is not None:
        s_base = s_origin or source
        t_base = t_origin or target
        if not (isinstance(s_base, type) and isinstance(t_base, type)):
            return source == target
        if not issubclass(s_base, t_base):
            return False
        s_args, t_args = typing.get_args(source), typing.get_args(target)
        if not s_args or not t_args:
            return True
        return len(s_args) == len(t_args) and all(
            is_compatible(a, b) for a, b in zip(s_args, t_args, strict=True)
        )
    if isinstance(source, type) and isinstance(target, type):
        return issubclass(source, target)
    return source == target


def conforms(value: object, tp: object) -> bool:
    """Whether a message ``value`` is of the port type ``tp``, as far as Python can tell
    at run time.

    Plain classes are checked with ``isinstance`` (``int`` and ``float`` along the numeric
    tower, so ``numpy.int64(3)`` is an ``int`` and ``3`` a ``float``), a ``Union`` by its
    members, a generic by its origin only (``list[Pose]`` accepts any list: checking every
    element of every message would cost more than the check is worth).  Types Python
    cannot check (type variables, protocols that are not runtime-checkable) accept all.

    >>> conforms(3, float), conforms("t", int), conforms([1], list[str]), conforms(None, int)
    (True, False, True, False)
    """
    try:
        classes = _classes(tp)
    except TypeError:  # unhashable annotations are rare; work them out each time
        classes = _classes.__wrapped__(tp)
    return classes is None or isinstance(value, classes)


@functools.lru_cache(maxsize=1024)
def _classes(tp: object) -> tuple[type, ...] | None:
    """The classes a value of type ``tp`` is an instance of one of, or ``None`` for
    anything (worked out once per type: the runtime asks for every message)."""
    if tp is Any or tp is object:
        return None
    members = _union_members(tp)
    if members is not None:
        found: list[type] = []
        for m in members:
            classes = _classes(m)
            if classes is None:
                return None
            found += classes
        return tuple(found)
    if tp is None or tp is type(None):
        return (type(None),)
    cls = typing.get_origin(tp) or tp
    if not isinstance(cls, type):
        return None
    checked = _NUMERIC.get(cls, cls)
    try:
        isinstance(None, checked)
    except TypeError:  # a protocol that is not runtime-checkable
        return None
    return (checked,)
