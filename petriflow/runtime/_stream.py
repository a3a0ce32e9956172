"""Streamed run records (``petriflow-record/2``): written as the run goes, in bounded memory.

A long run cannot keep its firings in memory (an hour of a robot is hundreds of millions),
nor write them as JSON (tens of bytes a firing).  A streamed record is a file of *frames*,
appended as the run goes and never rewritten:

======  ===========================================================================
frame   payload (zlib-compressed)
======  ===========================================================================
``N``   a net: ``{"name": ..., "transitions": [names in index order]}`` (JSON)
``S``   a segment begins: ``{"net": index of its N frame, "reason": ..., "start": ...}``
``F``   a chunk of the open segment's firings: transition numbers of its net, little-endian
        unsigned integers of 1, 2 or 4 bytes (the fewest that number every transition)
``I``   incidents: a JSON list of lines (those since the last ``I`` frame)
``E``   the open segment ends: ``{"end": {place: tokens}, "firings": count}``
``Z``   the record is closed: ``{"segments": count, "firings": count}``
======  ===========================================================================

The file starts with the line ``petriflow-record/2``; each frame is its kind (one ASCII
byte), the payload's length (4 bytes, little-endian), the payload, and the CRC-32 of kind
and payload (4 bytes).  Numbering transitions by the record's own ``N`` frame keeps a
record readable by a later petriflow whose compiler orders a net differently: replay maps
them to the given net by name.

**What a crash leaves.**  Each frame is built whole in memory and handed to the operating
system in one write followed by a flush, at least every :data:`CHUNK` firings or
:data:`FLUSH_SECONDS` seconds (checked every :data:`CHECK_EVERY` firings), so a process
that dies (killed, crashed, out of memory) leaves every frame written before it intact; a
frame it was writing is cut off, which its length and CRC reveal.  :func:`open_record`
refuses a record without its ``Z`` frame unless asked for ``partial=True``, which reads the
whole frames before the cut (the open segment then has no end marking to check).  Closing
a record also ``fsync``\\ s it, so a closed record survives a crash of the machine too.
"""

from __future__ import annotations

import json
import os
import struct
import time
import zlib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from petriflow.errors import RecordError
from petriflow.nets import Net

if TYPE_CHECKING:
    from petriflow.runtime._record import Record

__all__ = ["CHUNK", "RecordFile", "RecordWriter", "SegmentHead", "is_streamed", "open_record"]

#: the first line of a streamed record
MAGIC = b"petriflow-record/2\n"
FORMAT = "petriflow-record/2"
#: firings per chunk at most (a chunk of 2-byte numbers is 128 KiB before compression)
CHUNK = 65_536
#: how many firings go by between two looks at the clock for a timely flush
CHECK_EVERY = 4_096
#: a chunk is written at least this often (wall seconds) while firings come in
FLUSH_SECONDS = 1.0
#: zlib's fastest level for firings: 4% larger than its default, 9x faster (it runs on
#: the run's thread)
_CHUNK_LEVEL = 1
_HEAD = struct.Struct("<cI")
_CRC = struct.Struct("<I")
_KINDS = {b"N": "net", b"S": "segment start", b"F": "firings chunk", b"I": "incidents",
          b"E": "segment end", b"Z": "closing frame"}
#: a frame larger than this is damage, not a frame this module wrote
_MAX_FRAME = 1 << 30


def _width(transitions: int) -> int:
    """Bytes per transition number for a net of ``transitions`` transitions."""
    return 1 if transitions <= 1 << 8 else 2 if transitions <= 1 << 16 else 4


_DTYPES: dict[int, np.dtype[Any]] = {1: np.dtype("<u1"), 2: np.dtype("<u2"), 4: np.dtype("<u4")}


def _frame(kind: bytes, payload: bytes, level: int = 6) -> bytes:
    data = zlib.compress(payload, level)
    return _HEAD.pack(kind, len(data)) + data + _CRC.pack(zlib.crc32(kind + data))


def _json(value: object) -> bytes:
    return json.dumps(value, ensure_ascii=False, separators=(",", ":")).encode("utf-8")


def is_streamed(path: str | Path) -> bool:
    """Whether the file at ``path`` starts as a streamed record does (else it may be JSON)."""
    with open(path, "rb") as file:
        return file.read(len(MAGIC)) == MAGIC


class RecordWriter:
    """Write a streamed record to ``path`` as a run goes (the sink the runtime fires into).

    The runtime calls :meth:`begin` for each segment, reports firings with :meth:`append`
    and :meth:`extend` (transition indices of the segment's net), and :meth:`close` at the
    end; memory stays bounded by one chunk whatever the length of the run.  A record may be
    closed and written on again (a runtime that runs after :meth:`close`): the closing
    frames are then cut off and the segment goes on.

    >>> import pathlib, tempfile
    >>> net = Net.from_arcs(pre={"t": ["p"], "u": ["q"]}, post={"t": ["q"], "u": ["p"]},
    ...                     initial={"p": 1}, name="flip")
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.pfr"
    >>> writer = RecordWriter(path)
    >>> writer.begin(net, None, "start")
    >>> writer.extend([0, 1] * 1000)
    >>> writer.close({"p": 1}, ["one incident"])
    >>> record = open_record(path)
    >>> record.heads[0].firings, record.incidents, path.stat().st_size < 300
    (2000, ('one incident',), True)
    """

    def __init__(self, path: str | os.PathLike[str], *, chunk: int = CHUNK) -> None:
        self.path = Path(path)
        self._chunk = chunk
        self._file: IO[bytes] | None = open(self.path, "wb")  # noqa: SIM115 (lives with us)
        self._buf: list[int] = []
        self._check = CHECK_EVERY
        self._last = time.monotonic()
        self._nets: list[Net] = []
        self._dtype = _DTYPES[1]
        self._open = False
        self._segments = 0
        self._count = 0  # firings of the open segment
        self._total = 0
        self._incidents = 0
        self._reopen_at = -1
        self._write(MAGIC)

    # -- the runtime's side ------------------------------------------------------------

    def append(self, t: int) -> None:
        """Record one firing (transition index ``t`` of the open segment's net)."""
        buf = self._buf
        buf.append(t)
        if len(buf) >= self._check:
            self._spill()

    def extend(self, ts: Iterable[int]) -> None:
        """Record firings in order (a fused step)."""
        buf = self._buf
        buf.extend(ts)
        if len(buf) >= self._check:
            self._spill()

    def begin(self, net: Net, start: Mapping[str, int] | None, reason: str) -> None:
        """A segment of ``net`` begins at ``start`` (``None``: the initial marking)."""
        if self._open:
            raise AssertionError("a segment begins while another is open")
        self._reopen()
        index = next((i for i, n in enumerate(self._nets) if n is net or n == net), None)
        if index is None:
            index = len(self._nets)
            self._nets.append(net)
            self._write(_frame(b"N", _json({"name": net.name, "transitions":
                                            [t.name for t in net.transitions]})))
        self._dtype = _DTYPES[_width(len(net.transitions))]
        self._write(_frame(b"S", _json({"net": index, "reason": reason,
                                        "start": None if start is None else dict(start)})))
        self._open, self._count = True, 0

    def end(self, end: Mapping[str, int], incidents: Sequence[str] = ()) -> None:
        """The open segment ends in marking ``end``; ``incidents`` are all of the run's so
        far (those not yet written are)."""
        self._reopen()
        self._write_chunk()
        self._write_incidents(incidents)
        self._write(_frame(b"E", _json({"end": dict(end), "firings": self._count})))
        self._open = False
        self._segments += 1
        self._total += self._count

    def flush(self) -> None:
        """Write the firings held back as a chunk now."""
        if self._file is not None:
            self._write_chunk()

    def close(self, end: Mapping[str, int], incidents: Sequence[str] = ()) -> None:
        """End the open segment in ``end`` and close the record (then ``fsync`` it)."""
        if self._file is None:
            if not self._buf:  # closed, and nothing fired since
                return
            self._reopen()
        if self._file is None:
            raise AssertionError("a reopened record has no file")
        self._write_chunk()
        offset, written = self._file.tell(), self._incidents
        self.end(end, incidents)
        self._write(_frame(b"Z", _json({"segments": self._segments, "firings": self._total})))
        os.fsync(self._file.fileno())
        self._file.close()
        self._file, self._reopen_at = None, offset
        # what a later run appends continues this segment: the frames from ``offset`` on
        # (these incidents, the segment's end, the closing frame) are then cut off
        self._incidents = written
        self._segments -= 1
        self._total -= self._count
        self._open = True

    def discard(self) -> None:
        """Close and remove the record (of a run that could not start)."""
        if self._file is not None:
            self._file.close()
            self._file = None
        self.path.unlink(missing_ok=True)

    def snapshot(self, end: Mapping[str, int], incidents: Sequence[str] = ()) -> RecordFile:
        """The record as it is now, its open segment ending in ``end`` and with all of
        ``incidents`` (what :attr:`petriflow.runtime.Runtime.record` gives)."""
        if self._file is not None:
            self._write_chunk()
        record = open_record(self.path, partial=True)
        if record.complete:
            return record
        last = record.heads[-1]
        heads = (*record.heads[:-1], replace(last, end=dict(end)))
        return RecordFile(record.source, heads,
                          (*record.incidents, *incidents[self._incidents:]), False)

    # -- writing -----------------------------------------------------------------------

    def _reopen(self) -> None:
        if self._file is not None:
            return
        file = open(self.path, "r+b")  # noqa: SIM115 (lives with us)
        file.seek(self._reopen_at)
        file.truncate()
        self._file = file

    def _write(self, data: bytes) -> None:
        if self._file is None:
            raise AssertionError("write to a closed record")
        self._file.write(data)
        self._file.flush()

    def _spill(self) -> None:
        now = time.monotonic()
        if len(self._buf) >= self._chunk or now - self._last >= FLUSH_SECONDS:
            self._reopen()
            self._write_chunk()
        else:
            self._check = len(self._buf) + CHECK_EVERY

    def _write_chunk(self) -> None:
        buf = self._buf
        self._last = time.monotonic()
        self._check = CHECK_EVERY
        if not buf:
            return
        if not self._open:
            raise AssertionError("firings recorded outside a segment")
        size = self._chunk
        for i in range(0, len(buf), size):
            part = buf[i:i + size]
            self._write(_frame(b"F", np.asarray(part, dtype=self._dtype).tobytes(),
                               _CHUNK_LEVEL))
            self._count += len(part)
        buf.clear()

    def _write_incidents(self, incidents: Sequence[str]) -> None:
        new = list(incidents[self._incidents:])
        if new:
            self._write(_frame(b"I", _json(new)))
            self._incidents += len(new)


# -- reading ---------------------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class SegmentHead:
    """What a streamed record says of one segment: its ``net``'s name, why it began
    (``reason``), its ``start`` and ``end`` markings (``None``: the net's initial marking;
    for ``end``, not recorded), and how many ``firings`` its chunks hold."""

    net: str
    reason: str
    start: Mapping[str, int] | None
    end: Mapping[str, int] | None
    firings: int
    #: the transition names its numbers stand for (the record's numbering of its net)
    transitions: tuple[str, ...] = field(repr=False)
    #: (offset, length) of each firings chunk's payload in the file
    chunks: tuple[tuple[int, int], ...] = field(repr=False)


@dataclass(frozen=True, slots=True)
class RecordFile:
    """A streamed record on disk, indexed but not loaded: :func:`open_record` makes it,
    :func:`~petriflow.runtime.replay` checks it chunk by chunk, :meth:`numbers` reads a
    segment's firings and :meth:`to_record` loads it whole."""

    source: str
    heads: tuple[SegmentHead, ...]
    incidents: tuple[str, ...]
    #: whether the record was closed (a record read with ``partial=True`` may not be)
    complete: bool

    def numbers(self, index: int) -> Iterator[npt.NDArray[np.int64]]:
        """The firings of segment ``index``, chunk by chunk, as numbers of its
        :attr:`SegmentHead.transitions`; a damaged chunk raises
        :class:`~petriflow.errors.RecordError` naming it."""
        head = self.heads[index]
        dtype = _DTYPES[_width(len(head.transitions))]
        limit = len(head.transitions)
        total = 0
        with open(self.source, "rb") as file:
            for k, (offset, length) in enumerate(head.chunks):
                file.seek(offset)
                data = file.read(length)
                where = f"segments[{index}].chunks[{k}]"
                try:
                    raw = zlib.decompress(data)
                except zlib.error as error:
                    raise _bad(self.source, where, offset,
                               f"does not decompress ({error})") from None
                if len(raw) % dtype.itemsize:
                    raise _bad(self.source, where, offset,
                               f"holds {len(raw)} bytes, not a whole number of "
                               f"{dtype.itemsize}-byte transition numbers")
                numbers = np.frombuffer(raw, dtype=dtype).astype(np.int64)
                if numbers.size and int(numbers.max()) >= limit:
                    raise _bad(self.source, where, offset,
                               f"names transition number {int(numbers.max())}; net "
                               f"{head.net!r} of the record has {limit} transitions")
                total += numbers.size
                yield numbers
        if total != head.firings:
            raise _bad(self.source, f"segments[{index}].end", head.chunks[-1][0] if
                       head.chunks else 0, f"says the segment fired {head.firings} times, "
                       f"but its chunks hold {total} firings")

    def to_record(self) -> Record:
        """The whole record as a :class:`~petriflow.runtime.Record` (every firing in
        memory, by name)."""
        from petriflow.runtime._record import Record, Segment

        segments = []
        for i, head in enumerate(self.heads):
            names = head.transitions
            firings = tuple(names[t] for chunk in self.numbers(i) for t in chunk.tolist())
            segments.append(Segment(head.net, firings, head.start, head.end, head.reason))
        return Record(tuple(segments), self.incidents, self.source)


def _bad(file: str, element: str, offset: int, detail: str) -> RecordError:
    return RecordError(f"not a petriflow run record: {element} (byte {offset}) {detail}",
                       file=file, element=element)


def _payload(data: bytes, file: str, element: str, offset: int) -> Any:
    """A JSON frame's value."""
    try:
        return json.loads(zlib.decompress(data).decode("utf-8"))
    except (zlib.error, UnicodeDecodeError, ValueError, RecursionError) as error:
        raise _bad(file, element, offset, f"is not compressed JSON ({error})") from None


def _marking(value: object, file: str, element: str, offset: int) -> dict[str, int] | None:
    if value is None:
        return None
    if not isinstance(value, dict) or not all(
            isinstance(k, str) and type(v) is int and v >= 0 for k, v in value.items()):
        raise _bad(file, element, offset, "is no marking; a marking is {place: tokens >= 0}")
    return value


def _frames(file: IO[bytes], source: str, size: int) -> Iterator[tuple[bytes, int, int, bytes]]:
    """``(kind, payload offset, payload length, payload)`` of each frame; an ``F`` frame's
    payload is not read (``b""``); a cut-off frame ends the iteration with kind ``b""``."""
    offset = len(MAGIC)
    file.seek(offset)
    number = 0
    while offset < size:
        head = file.read(_HEAD.size)
        if len(head) < _HEAD.size:
            yield b"", offset, 0, b""
            return
        kind, length = _HEAD.unpack(head)
        where = f"frame {number}"
        if kind not in _KINDS:
            raise _bad(source, where, offset, f"is of kind {kind!r}; a record's frames are "
                                              f"{', '.join(k.decode() for k in _KINDS)}")
        if length > _MAX_FRAME:
            raise _bad(source, where, offset, f"claims {length} bytes")
        start = offset + _HEAD.size
        if start + length + _CRC.size > size:
            yield b"", offset, 0, b""
            return
        data = file.read(length)
        (crc,) = _CRC.unpack(file.read(_CRC.size))
        if zlib.crc32(kind + data) != crc:
            raise _bad(source, f"{where} ({_KINDS[kind]})", offset,
                       "fails its checksum: the file is damaged")
        yield kind, start, length, b"" if kind == b"F" else data
        offset = start + length + _CRC.size
        number += 1


def open_record(path: str | Path, *, partial: bool = False) -> RecordFile:
    """Index the streamed record at ``path`` (its firings stay on disk).

    A file that is no streamed record, or is damaged, raises
    :class:`~petriflow.errors.RecordError` naming the file and the part at fault; so does
    a record that was never closed (its run crashed, or is still going), unless
    ``partial=True``, which reads the whole chunks before the cut.  Example:
    :class:`RecordWriter`.
    """
    source = str(path)
    with open(path, "rb") as file:
        if file.read(len(MAGIC)) != MAGIC:
            raise RecordError(f"not a petriflow run record: it does not start with the line "
                              f"{FORMAT!r}", file=source, element="format")
        size = os.fstat(file.fileno()).st_size
        return _index(file, source, size, partial)


def _index(file: IO[bytes], source: str, size: int, partial: bool) -> RecordFile:
    nets: list[tuple[str, tuple[str, ...]]] = []
    heads: list[SegmentHead] = []
    incidents: list[str] = []
    current: dict[str, Any] | None = None
    closed = False
    for kind, offset, length, data in _frames(file, source, size):
        where = f"segments[{len(heads)}]"
        if kind == b"":
            if partial:
                break
            raise _bad(source, "the end", offset,
                       f"is cut off in the middle of a frame after {len(heads)} whole "
                       f"segments: the run did not close its record (it crashed, or still "
                       f"runs); replay with partial=True (petriflow replay --partial) "
                       f"checks the whole chunks before the cut")
        if closed:
            raise _bad(source, "the closing frame", offset, "is followed by more frames")
        if kind == b"N":
            value = _payload(data, source, f"nets[{len(nets)}]", offset)
            if not (isinstance(value, dict) and isinstance(value.get("name"), str)
                    and isinstance(value.get("transitions"), list)
                    and all(isinstance(t, str) for t in value["transitions"])):
                raise _bad(source, f"nets[{len(nets)}]", offset,
                           "is no net; a net frame holds {name, transitions}")
            nets.append((value["name"], tuple(value["transitions"])))
        elif kind == b"S":
            if current is not None:
                raise _bad(source, f"{where}.start", offset, "begins a segment while "
                                                              "another is open")
            value = _payload(data, source, f"{where}.start", offset)
            if not isinstance(value, dict) or type(value.get("net")) is not int or \
                    not 0 <= value["net"] < len(nets):
                raise _bad(source, f"{where}.net", offset,
                           f"names no net of the record (it has {len(nets)})")
            from petriflow.runtime._record import REASONS

            if value.get("reason") not in REASONS:
                raise _bad(source, f"{where}.reason", offset,
                           f"is {value.get('reason')!r}; a segment begins for one of: "
                           f"{', '.join(REASONS)}")
            current = {"net": value["net"], "reason": value["reason"], "chunks": [],
                       "start": _marking(value.get("start"), source, f"{where}.start", offset)}
        elif kind == b"F":
            if current is None:
                raise _bad(source, f"{where}.chunks", offset, "holds firings outside a "
                                                              "segment")
            current["chunks"].append((offset, length))
        elif kind == b"I":
            value = _payload(data, source, "incidents", offset)
            if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
                raise _bad(source, "incidents", offset, "is not a list of lines")
            incidents.extend(value)
        elif kind == b"E":
            value = _payload(data, source, f"{where}.end", offset)
            if current is None or not isinstance(value, dict) or \
                    type(value.get("firings")) is not int:
                raise _bad(source, f"{where}.end", offset, "ends no open segment")
            heads.append(_head(nets, current, _marking(value.get("end"), source,
                                                       f"{where}.end", offset),
                               value["firings"], source, where, offset))
            current = None
        else:
            closed = True
    if not closed and not partial:
        raise _bad(source, "the end", size,
                   f"comes after {len(heads)} whole segments without the closing frame: the "
                   f"run did not close its record (it crashed, or still runs); replay with "
                   f"partial=True (petriflow replay --partial) checks what it holds")
    if current is not None:
        heads.append(_head(nets, current, None, None, source, f"segments[{len(heads)}]", size))
    if not heads:
        raise _bad(source, "segments", size, "are none; a record holds at least one segment")
    return RecordFile(source, tuple(heads), tuple(incidents), closed)


def _head(nets: list[tuple[str, tuple[str, ...]]], current: dict[str, Any],
          end: dict[str, int] | None, count: int | None, source: str, where: str,
          offset: int) -> SegmentHead:
    name, transitions = nets[current["net"]]
    chunks = tuple(current["chunks"])
    if count is None:  # an open segment: its chunks say how long it is
        width = _width(len(transitions))
        count = 0
        with open(source, "rb") as file:
            for k, (at, length) in enumerate(chunks):
                file.seek(at)
                try:
                    count += len(zlib.decompress(file.read(length))) // width
                except zlib.error as error:
                    raise _bad(source, f"{where}.chunks[{k}]", at,
                               f"does not decompress ({error})") from None
    return SegmentHead(name, current["reason"], current["start"], end, count, transitions,
                       chunks)
