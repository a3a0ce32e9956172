"""The typed wire format of a token's message: what one part sends another.

A message is one buffer: a little-endian ``uint32`` header length, a JSON header, then the
raw bytes of every numpy array and ``bytes`` value the message holds, each aligned to 64
bytes.  The header describes the value as a tree: JSON scalars, lists, string-keyed
dicts, and tagged objects for what JSON lacks (``{"$t": [...]}`` a tuple, ``{"$a": i,
"dtype": ..., "shape": ...}`` the ``i``-th array, ``{"$B": n}`` bytes, ``{"$o": "Class",
"f": {...}}`` an object of a class the graph declares).  The receiver builds arrays as
read-only views of the buffer it received (no copy) and objects only of the classes in
its ``types`` table, built from the port types the graph declares: nothing is imported or
unpickled, so a message can carry no code.  An object of another class is refused when it
is sent.

A message that is one ``int`` (in the range of an ``int64``) or one ``float``, the most
common and the one whose crossing costs most relative to its size, skips JSON: its length
word is ``0xFFFFFFFF`` (no header is that long), then a byte ``q`` or ``d`` and the number
as a little-endian ``int64`` or ``float64``, 13 bytes in all.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import struct
import sys
import typing
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from petriflow.errors import RunError
from petriflow.graph import Graph

__all__ = ["decode", "encode", "message_types"]

_ALIGN = 64
_HEADER = struct.Struct("<I")
_SCALARS = (bool, int, float, str, type(None))
#: ``json.dumps(tree, separators=...)`` builds an encoder on every call: one, made once
_JSON = json.JSONEncoder(separators=(",", ":"), allow_nan=True).encode
#: the length word of a message that is one number, and its layouts (kind byte, number)
_NUMBER = 0xFFFFFFFF
_INT = struct.Struct("<IBq")
_FLOAT = struct.Struct("<IBd")
_INT_KIND, _FLOAT_KIND = ord("q"), ord("d")
_INT_RANGE = range(-(1 << 63), 1 << 63)


def _walk_type(tp: Any, found: dict[str, type], seen: set[int]) -> None:
    if id(tp) in seen:
        return
    seen.add(id(tp))
    for arg in typing.get_args(tp):
        _walk_type(arg, found, seen)
    origin = typing.get_origin(tp)
    if origin is not None or not isinstance(tp, type) or tp in _SCALARS:
        return
    if tp.__module__ in ("builtins", "numpy", "typing", "collections.abc"):
        return
    found.setdefault(tp.__qualname__, tp)
    try:
        hints = typing.get_type_hints(tp)
    except Exception:  # annotations that do not all resolve (rosbags' message classes)
        hints = dict(getattr(tp, "__annotations__", {}))
    module = vars(sys.modules[tp.__module__]) if tp.__module__ in sys.modules else {}
    for hint in hints.values():
        if isinstance(hint, str):  # a bare class name of the class's own module
            hint = module.get(hint) if hint.isidentifier() else None
        _walk_type(hint, found, seen)


def message_types(graph: Graph, extra: Iterable[type] = ()) -> dict[str, type]:
    """The classes a message of ``graph`` may hold: every declared port type of every node
    (sub-graphs included), the types of their fields, and ``extra``.

    >>> from petriflow.graph import Graph, node
    >>> class Pose:
    ...     x: float
    >>> @node
    ... def a() -> Pose:
    ...     return Pose()
    >>> g = Graph("g"); _ = g.add(a, "a")
    >>> sorted(message_types(g))
    ['Pose']
    """
    found: dict[str, type] = {}
    seen: set[int] = set()
    stack = [graph]
    while stack:
        g = stack.pop()
        for inst in g.nodes.values():
            if isinstance(inst.type, Graph):
                stack.append(inst.type)
            for port in inst.spec.ports():
                _walk_type(port.type, found, seen)
    for tp in extra:
        _walk_type(tp, found, seen)
    return found


class _Encoder:
    def __init__(self, types: Mapping[str, type]) -> None:
        self.types = types
        self.buffers: list[memoryview] = []

    def blob(self, data: memoryview) -> int:
        self.buffers.append(data)
        return len(self.buffers) - 1

    def tree(self, value: Any) -> Any:
        if value is None or isinstance(value, bool | str):
            return value
        if isinstance(value, int | float) and type(value) in (int, float):
            return value
        if isinstance(value, np.ndarray):
            if value.dtype.hasobject:
                raise RunError(f"a numpy array of dtype {value.dtype} holds Python objects; "
                               f"only arrays of numbers cross parts")
            array = np.ascontiguousarray(value)
            return {"$a": self.blob(array.data.cast("B")), "dtype": array.dtype.str,
                    "shape": list(array.shape)}
        if isinstance(value, np.generic):
            return {"$s": value.dtype.str, "v": value.item()}
        if isinstance(value, bytes | bytearray):
            data = memoryview(bytes(value))
            self.blob(data)
            return {"$B": data.nbytes}
        if type(value) is list:
            return [self.tree(v) for v in value]
        if type(value) is tuple:
            return {"$t": [self.tree(v) for v in value]}
        if type(value) is dict:
            if all(isinstance(k, str) and not k.startswith("$") for k in value):
                return {k: self.tree(v) for k, v in value.items()}
            return {"$d": [[self.tree(k), self.tree(v)] for k, v in value.items()]}
        cls = type(value)
        name = cls.__qualname__
        if self.types.get(name) is not cls:
            raise RunError(f"a message holds a {name} ({cls.__module__}), which no port of "
                           f"the graph declares; only declared port types (and their "
                           f"fields' types) cross parts")
        if isinstance(value, enum.Enum):
            return {"$o": name, "e": self.tree(value.value)}
        if isinstance(value, tuple):
            return {"$o": name, "t": [self.tree(v) for v in value]}
        return {"$o": name, "f": {k: self.tree(v) for k, v in _fields(value).items()}}


def _fields(value: Any) -> dict[str, Any]:
    if dataclasses.is_dataclass(value):
        return {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
    out = dict(getattr(value, "__dict__", {}))
    for cls in type(value).__mro__:
        for name in getattr(cls, "__slots__", ()):
            if name not in ("__dict__", "__weakref__") and hasattr(value, name):
                out[name] = getattr(value, name)
    return out


def encode(value: Any, types: Mapping[str, type]) -> tuple[int, list[tuple[int, memoryview]]]:
    """Lay ``value`` out as one message: its total length and ``(offset, bytes)`` pieces
    to copy into a buffer of that length (so that the array bytes are copied once, into
    the transport's buffer).

    >>> n, pieces = encode({"a": 1}, {})
    >>> buf = bytearray(n)
    >>> for at, piece in pieces:
    ...     buf[at:at + len(piece)] = piece
    >>> decode(memoryview(buf), {})
    {'a': 1}
    """
    kind = type(value)
    if kind is int and value in _INT_RANGE:
        return _INT.size, [(0, memoryview(_INT.pack(_NUMBER, _INT_KIND, value)))]
    if kind is float:
        return _FLOAT.size, [(0, memoryview(_FLOAT.pack(_NUMBER, _FLOAT_KIND, value)))]
    enc = _Encoder(types)
    tree = enc.tree(value)
    header = _JSON(tree).encode()
    # a message of no array and no bytes (most of them) is this one piece
    pieces = [(0, memoryview(_HEADER.pack(len(header)) + header))]
    at = _HEADER.size + len(header)
    for data in enc.buffers:
        at = -(-at // _ALIGN) * _ALIGN
        pieces.append((at, data))
        at += data.nbytes
    return at, pieces


class _Decoder:
    def __init__(self, data: memoryview, start: int, types: Mapping[str, type]) -> None:
        self.data = data
        self.types = types
        self.at = start

    def block(self, nbytes: int) -> memoryview:
        at = -(-self.at // _ALIGN) * _ALIGN
        if at + nbytes > len(self.data):
            raise RunError("a message is shorter than its header says: it was cut in transit")
        self.at = at + nbytes
        return self.data[at:at + nbytes]

    def tree(self, node: Any) -> Any:
        if isinstance(node, list):
            return [self.tree(v) for v in node]
        if not isinstance(node, dict):
            return node
        if "$t" in node:
            return tuple(self.tree(v) for v in node["$t"])
        if "$a" in node:
            dtype = np.dtype(node["dtype"])
            if dtype.hasobject:
                raise RunError("a message names an array of Python objects; refused")
            shape = tuple(int(n) for n in node["shape"])
            count = int(np.prod(shape)) if shape else 1
            array = np.frombuffer(self.block(count * dtype.itemsize), dtype=dtype)
            return array.reshape(shape)
        if "$s" in node:
            return np.dtype(node["$s"]).type(node["v"])
        if "$B" in node:
            return bytes(self.block(int(node["$B"])))
        if "$d" in node:
            return {self.tree(k): self.tree(v) for k, v in node["$d"]}
        if "$o" in node:
            name = node["$o"]
            cls = self.types.get(name)
            if cls is None:
                raise RunError(f"a message holds a {name!r}, which no port of the graph "
                               f"declares; refused")
            if "e" in node:
                return cls(self.tree(node["e"]))
            if "t" in node:
                return cls(*(self.tree(v) for v in node["t"]))
            obj: Any = object.__new__(cls)
            for key, value in node["f"].items():
                object.__setattr__(obj, key, self.tree(value))
            return obj
        return {k: self.tree(v) for k, v in node.items()}


def decode(data: memoryview, types: Mapping[str, type]) -> Any:
    """The value :func:`encode` laid out in ``data`` (example there); arrays are read-only
    views of ``data``.  A message that does not parse raises :class:`RunError`."""
    try:
        (length,) = _HEADER.unpack_from(data, 0)
        if length == _NUMBER:
            layout = _INT if len(data) > 4 and data[4] == _INT_KIND else _FLOAT
            _, kind, number = layout.unpack(data)
            if kind not in (_INT_KIND, _FLOAT_KIND):
                raise ValueError(f"no number of kind {kind}")
            return number
        # the header is ASCII JSON (a bad byte is a UnicodeDecodeError, a ValueError)
        tree = json.loads(str(data[_HEADER.size:_HEADER.size + length], "utf-8"))
    except (struct.error, ValueError) as error:
        raise RunError(f"a message does not parse: {error}") from None
    if not isinstance(tree, list | dict):  # a scalar: no tags, no blocks
        return tree
    return _Decoder(data, _HEADER.size + length, types).tree(tree)
