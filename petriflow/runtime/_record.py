"""Run records and the replay conformance check.

A record is what a run did, in net terms: a sequence of segments, each the firing sequence
of one net from a start marking.  A run that never changes its graph or its marking from
outside the token game has one segment starting at the net's initial marking; a change
(a graph edit, an activity reset) starts a new segment from the marking carried over.

A record lives in memory (:class:`Record`, segments of transition names; written as JSON,
``petriflow-record/1``, by :func:`save_record`) or streams to disk as the run goes
(``Runtime(record=path)``, ``petriflow-record/2``, :mod:`petriflow.runtime._stream`;
:func:`open_record` indexes it without loading it).  :func:`load_record` reads both.

:func:`replay` checks a record against the nets with the semantics of
:func:`petriflow.nets.fire` only (played fast by :func:`petriflow.nets.fire_prefix`, with
``fire`` itself raising where a firing is not enabled), so it is independent of the
runtime's own firing code: a record that replays is a run the model allows.  What is not
a record (a file that is not UTF-8 JSON, nested too deeply, a key missing, unknown or of
the wrong type, no segments; a streamed file damaged or cut off) and a record that is not
a run of its nets (a segment of another net, a transition or place the net lacks, a firing
it does not enable, another end marking) are refused with a
:class:`~petriflow.errors.RecordError` naming the file and the part at fault.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, NoReturn

import numpy as np
import numpy.typing as npt

from petriflow.errors import FiringError, RecordError, ReplayError
from petriflow.nets import Marking, Net, fire, fire_prefix
from petriflow.runtime._stream import RecordFile, SegmentHead, is_streamed, open_record
from petriflow.runtime._text import describe

__all__ = ["Record", "Segment", "load_record", "replay", "save_record"]

#: the format a record file names, and the keys of its document and of each segment
FORMAT = "petriflow-record/1"
_KEYS = ("format", "segments", "incidents")
_SEGMENT_KEYS = ("net", "reason", "firings", "start", "end")
#: why a segment begins: the run started, the graph changed, the activity was reset
REASONS = ("start", "change", "reset-activity")


class _Invalid(Exception):
    """One part of a record is not what a record holds (``element``: where, as a path)."""

    def __init__(self, element: str, detail: str) -> None:
        super().__init__(f"{element} {detail}")
        self.element = element
        self.detail = detail


def _kind(value: object) -> str:
    """How a value reads in a message about a JSON document: a scalar as JSON writes it,
    a container by its kind."""
    if value is None or isinstance(value, bool):
        return json.dumps(value)
    if type(value) in (str, int, float):
        return describe(value)
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "a list"
    return f"{describe(value)} ({type(value).__name__})"


def _check_tokens(tokens: object, element: str) -> None:
    if tokens is None:
        return
    if not isinstance(tokens, Mapping):
        raise _Invalid(element, f"is {_kind(tokens)}; a marking is {{place: tokens}} or null")
    for place, count in tokens.items():
        if not isinstance(place, str):
            raise _Invalid(element, f"names place {_kind(place)}; place names are strings")
        if isinstance(count, bool) or not isinstance(count, int) or count < 0:
            raise _Invalid(f"{element}[{place!r}]",
                           f"is {_kind(count)}; token counts are integers >= 0")


def _check_segment(net: object, firings: object, start: object, end: object,
                   reason: object) -> None:
    """Every field of a segment is of its type (what its constructor and the JSON reader
    both require)."""
    if not isinstance(net, str):
        raise _Invalid("net", f"is {_kind(net)}; a net is named by a string")
    if not isinstance(reason, str) or reason not in REASONS:
        raise _Invalid("reason", f"is {_kind(reason)}; a segment begins for one of: "
                                 f"{', '.join(REASONS)}")
    if isinstance(firings, str) or not isinstance(firings, Sequence):
        raise _Invalid("firings", f"is {_kind(firings)}; firings are a list of transition "
                                  f"names")
    for i, name in enumerate(firings):
        if not isinstance(name, str):
            raise _Invalid(f"firings[{i}]", f"is {_kind(name)}; a firing is a transition name "
                                            f"(a string)")
    _check_tokens(start, "start")
    _check_tokens(end, "end")


def _check_incidents(incidents: object) -> None:
    if isinstance(incidents, str) or not isinstance(incidents, Sequence):
        raise _Invalid("incidents", f"is {_kind(incidents)}; incidents are a list of lines")
    for i, line in enumerate(incidents):
        if not isinstance(line, str):
            raise _Invalid(f"incidents[{i}]", f"is {_kind(line)}; an incident is a line of "
                                              f"text")


def _refused(error: _Invalid, file: str | None, prefix: str = "") -> RecordError:
    element = prefix + error.element
    return RecordError(f"not a petriflow run record: {element} {error.detail}", file=file,
                       element=element)


def _frozen(tokens: Mapping[str, int] | None) -> Mapping[str, int] | None:
    return None if tokens is None else MappingProxyType(dict(tokens))


@dataclass(frozen=True, slots=True)
class Segment:
    """One net's part of a run: ``firings`` (transition names) from ``start``.

    ``start`` and ``end`` are ``{place: tokens}`` of the marked places; ``start=None`` means
    the net's initial marking.  ``reason`` says why the segment began (``"start"``,
    ``"reset-activity"``, ``"change"``).  A field of the wrong type raises
    :class:`~petriflow.errors.RecordError`.
    """

    net: str
    firings: tuple[str, ...]
    start: Mapping[str, int] | None = None
    end: Mapping[str, int] | None = None
    reason: str = "start"

    def __post_init__(self) -> None:
        try:
            _check_segment(self.net, self.firings, self.start, self.end, self.reason)
        except _Invalid as error:
            raise RecordError(f"segment of net {describe(self.net)}: {error.element} "
                              f"{error.detail}", element=error.element) from None
        object.__setattr__(self, "firings", tuple(self.firings))
        object.__setattr__(self, "start", _frozen(self.start))
        object.__setattr__(self, "end", _frozen(self.end))

    def __repr__(self) -> str:
        start = "" if self.start is None else f", start={dict(self.start)!r}"
        return f"Segment({self.net!r}, {len(self.firings)} firings{start})"


@dataclass(frozen=True, slots=True)
class Record:
    """A run's firing record (its segments) and its ``incidents`` (one line each).

    A record has at least one segment: a record of no segments is not a record of a run.
    ``source`` names the file it was read from (it is not part of the value).
    """

    segments: tuple[Segment, ...]
    incidents: tuple[str, ...] = field(default=())
    source: str | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        segments = self.segments
        if isinstance(segments, str | bytes) or not isinstance(segments, Sequence):
            raise RecordError(f"a record's segments are a sequence of Segment, not "
                              f"{_kind(segments)}", file=self.source, element="segments")
        if not segments:
            raise RecordError("a record has no segments: a record of no segments is not a "
                              "record of a run", file=self.source, element="segments")
        for i, segment in enumerate(segments):
            if not isinstance(segment, Segment):
                raise RecordError(f"segments[{i}] is {_kind(segment)}, not a Segment",
                                  file=self.source, element=f"segments[{i}]")
        try:
            _check_incidents(self.incidents)
        except _Invalid as error:
            raise _refused(error, self.source) from None
        object.__setattr__(self, "segments", tuple(segments))
        object.__setattr__(self, "incidents", tuple(self.incidents))

    @property
    def firings(self) -> tuple[str, ...]:
        """Every firing of every segment, in order."""
        return tuple(t for s in self.segments for t in s.firings)

    def to_json(self) -> str:
        """The record as JSON text (what :func:`save_record` writes)."""
        data: dict[str, Any] = {
            "format": FORMAT,
            "segments": [{"net": s.net, "reason": s.reason, "firings": list(s.firings),
                          "start": None if s.start is None else dict(s.start),
                          "end": None if s.end is None else dict(s.end)}
                         for s in self.segments],
            "incidents": list(self.incidents),
        }
        return json.dumps(data, ensure_ascii=False, indent=1)

    @classmethod
    def from_json(cls, text: str | bytes, *, source: str | None = None) -> Record:
        """The record :meth:`to_json` wrote (text, or UTF-8 bytes); anything else raises
        :class:`~petriflow.errors.RecordError` naming ``source`` (the file) and the part
        at fault.

        >>> Record.from_json('{"format": "petriflow-record/1", "segments": [], '
        ...                  '"incidents": []}', source="run.json")
        Traceback (most recent call last):
        ...
        petriflow.errors.RecordError: run.json: not a petriflow run record: segments is \
an empty list; a record holds at least one segment
        """
        if isinstance(text, bytes | bytearray):
            try:
                text = bytes(text).decode("utf-8")
            except UnicodeDecodeError as error:
                raise RecordError(f"not a petriflow run record: byte {error.start} is not "
                                  f"UTF-8 (a record is UTF-8 JSON text)", file=source) from None
        try:
            data = json.loads(text)
        except RecursionError:
            raise RecordError("not a petriflow run record: its JSON is nested too deeply",
                              file=source) from None
        except ValueError as error:  # not JSON, or an integer of too many digits
            raise RecordError(f"not a petriflow run record: not JSON ({error})",
                              file=source) from None
        try:
            segments, incidents = _parse(data)
        except _Invalid as error:
            raise _refused(error, source) from None
        return cls(segments, incidents, source)


def _keys(data: object, keys: tuple[str, ...], element: str) -> dict[str, Any]:
    """``data`` as an object with exactly ``keys``."""
    if not isinstance(data, dict):
        raise _Invalid(element, f"is {_kind(data)}; expected an object with keys "
                                f"{', '.join(keys)}")
    missing = next((k for k in keys if k not in data), None)
    if missing is not None:
        raise _Invalid(element, f"has no key {missing!r}; it needs: {', '.join(keys)}")
    unknown = next((k for k in data if k not in keys), None)
    if unknown is not None:
        raise _Invalid(element, f"has key {describe(unknown)}, which a record does not use; "
                                f"its keys are: {', '.join(keys)}")
    return data


def _parse(data: object) -> tuple[tuple[Segment, ...], tuple[str, ...]]:
    """The segments and incidents of a decoded record document."""
    if isinstance(data, dict) and "format" in data and data["format"] != FORMAT:
        raise _Invalid("format", f"is {_kind(data['format'])}, expected {FORMAT!r}")
    doc = _keys(data, _KEYS, "the document")
    raw = doc["segments"]
    if not isinstance(raw, list):
        raise _Invalid("segments", f"is {_kind(raw)}; segments are a list")
    if not raw:
        raise _Invalid("segments", "is an empty list; a record holds at least one segment")
    segments = []
    for i, item in enumerate(raw):
        seg = _keys(item, _SEGMENT_KEYS, f"segments[{i}]")
        fields = (seg["net"], seg["firings"], seg["start"], seg["end"], seg["reason"])
        if not isinstance(fields[1], list):
            raise _Invalid(f"segments[{i}].firings", f"is {_kind(fields[1])}; firings are a "
                                                      f"list of transition names")
        try:
            _check_segment(*fields)
        except _Invalid as error:
            raise _Invalid(f"segments[{i}].{error.element}", error.detail) from None
        segments.append(Segment(*fields))
    _check_incidents(doc["incidents"])
    return tuple(segments), tuple(doc["incidents"])


def save_record(record: Record, path: str | Path) -> None:
    """Write ``record`` to ``path`` as JSON (``petriflow-record/1``; :func:`load_record`
    reads it back, example there)."""
    Path(path).write_text(record.to_json() + "\n", encoding="utf-8")


def load_record(path: str | Path) -> Record:
    """Read a record that :func:`save_record` (JSON) or a streamed run
    (:class:`~petriflow.runtime.RecordWriter`, ``Runtime(record=path)``) wrote, every
    firing into memory; :func:`open_record` indexes a long streamed record instead (it
    replays in bounded memory).  A file that holds no record raises
    :class:`~petriflow.errors.RecordError` naming the file and the part at fault.

    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.json"
    >>> save_record(Record((Segment("n", ("t",)),)), path)
    >>> load_record(path).firings
    ('t',)
    """
    if is_streamed(path):
        return open_record(path).to_record()
    return Record.from_json(Path(path).read_bytes(), source=str(path))


def replay(net: Net | Sequence[Net], record: Record | RecordFile) -> Marking:
    """Check that ``record`` is a run of ``net``; return the final marking.

    Each segment must be a firing sequence of its net (the one it names) from its start
    marking (the net's initial marking when ``start`` is ``None``), and must end in its
    recorded ``end`` marking.  ``net`` is one net for every segment, or one net per
    segment.  ``record`` is a :class:`Record` or a streamed record on disk
    (:func:`open_record`), checked chunk by chunk in bounded memory.  A record that is not
    such a run raises :class:`~petriflow.errors.ReplayError` (a
    :class:`~petriflow.errors.RecordError`) naming the record's file, the part at fault
    and, for a firing, the ``step`` (counted over the whole record) and the ``transition``.

    Every step is :func:`petriflow.nets.fire`'s, played by
    :func:`petriflow.nets.fire_prefix` (the same token game on bitsets, checked against
    ``fire`` in the tests) and, where a firing is not enabled, by ``fire`` itself, whose
    error the ``ReplayError`` carries.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 1}, name="n")
    >>> net.describe_marking(replay(net, Record((Segment("n", ("t",)),))))
    {'q': 1}
    >>> replay(net, Record((Segment("n", ("t", "t")),)))
    Traceback (most recent call last):
    ...
    petriflow.errors.ReplayError: step 1 of the record: transition 't' is not enabled: \
place 'p' holds 0 tokens, it needs 1
    """
    if isinstance(record, RecordFile):
        heads: Sequence[Segment | SegmentHead] = record.heads
    elif isinstance(record, Record):
        heads = record.segments
    else:
        raise RecordError(f"replay needs a Record, got {_kind(record)}")
    file, count = record.source, len(heads)
    if isinstance(net, Net):
        nets = [net] * count
    elif isinstance(net, Sequence) and all(isinstance(n, Net) for n in net):
        nets = list(net)
    else:
        raise RecordError(f"replay needs a Net or a sequence of Nets, got {_kind(net)}")
    if len(nets) != count:
        raise ReplayError(f"the record has {count} segments but {len(nets)} nets were given; "
                          f"give one net, or one per segment", file=file, element="segments")
    step = 0
    marking = Marking()
    for index, (n, head) in enumerate(zip(nets, heads, strict=True)):
        where = f"segments[{index}]"
        if head.net != n.name:
            raise ReplayError(f"segment {index} is a run of net {head.net!r}, but net "
                              f"{n.name!r} was given for it", step=step, file=file,
                              element=f"{where}.net")
        try:
            marking = n.initial if head.start is None else n.marking(head.start)
        except ValueError as error:
            raise ReplayError(f"segment {index} starts in a marking net {n.name!r} cannot "
                              f"hold: {error}", step=step, file=file,
                              element=f"{where}.start") from None
        chunks: Iterator[tuple[list[int], Sequence[str] | _Names]]
        if isinstance(head, Segment):
            index_of = n.transition_index
            chunks = iter([([index_of.get(name, -1) for name in head.firings],
                            head.firings)])
        elif isinstance(record, RecordFile):
            chunks = _numbered(n, head.transitions, record, index)
        first = step
        for ids, chunk_names in chunks:
            marking, fired = fire_prefix(n, marking, ids)
            if fired < len(ids):
                _refuse(n, marking, ids[fired], chunk_names[fired], step + fired,
                        step + fired - first, file, where)
            step += len(ids)
        if head.end is not None:
            try:
                end = n.marking(head.end)
            except ValueError as error:
                raise ReplayError(f"segment {index} ends in a marking net {n.name!r} cannot "
                                  f"hold: {error}", step=step, file=file,
                                  element=f"{where}.end") from None
            if end != marking:
                raise ReplayError(f"segment {index} ends in {n.describe_marking(marking)} but "
                                  f"the record says {dict(head.end)}", step=step, file=file,
                                  element=f"{where}.end")
    return marking


def _numbered(n: Net, names: tuple[str, ...], record: RecordFile, index: int,
              ) -> Iterator[tuple[list[int], _Names]]:
    """Segment ``index``'s chunks as indices of ``n`` (-1 for a name ``n`` lacks): the
    record numbers transitions by its own list of their names."""
    same = names == tuple(t.name for t in n.transitions)
    table = np.array([n.transition_index.get(name, -1) for name in names] or [0],
                     dtype=np.int64)
    for chunk in record.numbers(index):
        yield chunk.tolist() if same else table[chunk].tolist(), _Names(names, chunk)


class _Names:
    """The transition names of a chunk of numbers, looked up only where one is needed."""

    def __init__(self, names: Sequence[str], numbers: npt.NDArray[np.int64]) -> None:
        self._names, self._numbers = names, numbers

    def __getitem__(self, i: int) -> str:
        return self._names[int(self._numbers[i])]


def _refuse(n: Net, marking: Marking, t: int, name: str, step: int, position: int,
            file: str | None, where: str) -> NoReturn:
    """Raise the ReplayError of firing ``name`` (index ``t`` of ``n``, -1 when ``n`` has no
    such transition) at ``step``: ``fire``'s own error where the marking does not enable it."""
    element = f"{where}.firings[{position}]"
    if t < 0:
        raise ReplayError(f"step {step} of the record: net {n.name!r} has no "
                          f"transition {name!r}", step=step, transition=name,
                          file=file, element=element)
    try:
        fire(n, marking, t)
    except (FiringError, ValueError) as error:
        raise ReplayError(f"step {step} of the record: {error}", step=step,
                          transition=name, file=file, element=element) from None
    raise AssertionError(f"fire_prefix stopped before {name!r}, which fire() fires")
