"""Run records and the replay conformance check.

A record is what a run did, in net terms: a sequence of segments, each the firing sequence
of one net from a start marking.  A run that never changes its graph or its marking from
outside the token game has one segment starting at the net's initial marking; a change
(a graph edit, an activity reset) starts a new segment from the marking carried over.

:func:`replay` checks a record against the nets with :func:`petriflow.nets.fire` only, so
it is independent of the runtime's own firing code: a record that replays is a run the
model allows.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from petriflow.errors import FiringError, ReplayError
from petriflow.nets import Marking, Net, fire

__all__ = ["Record", "Segment", "load_record", "replay", "save_record"]


def _frozen(tokens: Mapping[str, int] | None) -> Mapping[str, int] | None:
    return None if tokens is None else MappingProxyType(dict(tokens))


@dataclass(frozen=True, slots=True)
class Segment:
    """One net's part of a run: ``firings`` (transition names) from ``start``.

    ``start`` and ``end`` are ``{place: tokens}`` of the marked places; ``start=None`` means
    the net's initial marking.  ``reason`` says why the segment began (``"start"``,
    ``"reset-activity"``, ``"change"``).
    """

    net: str
    firings: tuple[str, ...]
    start: Mapping[str, int] | None = None
    end: Mapping[str, int] | None = None
    reason: str = "start"

    def __post_init__(self) -> None:
        object.__setattr__(self, "firings", tuple(self.firings))
        object.__setattr__(self, "start", _frozen(self.start))
        object.__setattr__(self, "end", _frozen(self.end))

    def __repr__(self) -> str:
        start = "" if self.start is None else f", start={dict(self.start)!r}"
        return f"Segment({self.net!r}, {len(self.firings)} firings{start})"


@dataclass(frozen=True, slots=True)
class Record:
    """A run's firing record (its segments) and its ``incidents`` (one line each)."""

    segments: tuple[Segment, ...]
    incidents: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        object.__setattr__(self, "segments", tuple(self.segments))
        object.__setattr__(self, "incidents", tuple(self.incidents))

    @property
    def firings(self) -> tuple[str, ...]:
        """Every firing of every segment, in order."""
        return tuple(t for s in self.segments for t in s.firings)

    def to_json(self) -> str:
        """The record as JSON text (what :func:`save_record` writes)."""
        data: dict[str, Any] = {
            "format": "petriflow-record/1",
            "segments": [{"net": s.net, "reason": s.reason, "firings": list(s.firings),
                          "start": None if s.start is None else dict(s.start),
                          "end": None if s.end is None else dict(s.end)}
                         for s in self.segments],
            "incidents": list(self.incidents),
        }
        return json.dumps(data, ensure_ascii=False, indent=1)

    @classmethod
    def from_json(cls, text: str) -> Record:
        """The record :meth:`to_json` wrote; a malformed text raises ``ReplayError``."""
        try:
            data = json.loads(text)
            if data.get("format") != "petriflow-record/1":
                raise ValueError(f"format is {data.get('format')!r}, expected "
                                 f"'petriflow-record/1'")
            segments = tuple(Segment(s["net"], tuple(s["firings"]), s["start"], s["end"],
                                     s["reason"]) for s in data["segments"])
            return cls(segments, tuple(data.get("incidents", ())))
        except (ValueError, KeyError, TypeError, AttributeError) as error:
            raise ReplayError(f"not a petriflow run record: {error}") from None


def save_record(record: Record, path: str | Path) -> None:
    """Write ``record`` to ``path`` as JSON (:func:`load_record` reads it back).

    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.json"
    >>> save_record(Record((Segment("n", ("t",)),)), path)
    >>> load_record(path).firings
    ('t',)
    """
    Path(path).write_text(record.to_json() + "\n", encoding="utf-8")


def load_record(path: str | Path) -> Record:
    """Read a record that :func:`save_record` wrote (example there); a file that holds
    no record raises :class:`~petriflow.errors.ReplayError`."""
    return Record.from_json(Path(path).read_text(encoding="utf-8"))


def replay(net: Net | Sequence[Net], record: Record) -> Marking:
    """Check that ``record`` is a run of ``net``; return the final marking.

    Each segment must be a firing sequence of its net from its start marking (the net's
    initial marking when ``start`` is ``None``), and must end in its recorded ``end``
    marking.  ``net`` is one net for every segment, or one net per segment.  A firing the
    net does not allow raises :class:`~petriflow.errors.ReplayError` with the ``step``
    (counted over the whole record) and the ``transition``.

    Examples
    --------
    >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 1})
    >>> net.describe_marking(replay(net, Record((Segment("n", ("t",)),))))
    {'q': 1}
    >>> replay(net, Record((Segment("n", ("t", "t")),)))
    Traceback (most recent call last):
    ...
    petriflow.errors.ReplayError: step 1 of the record: transition 't' is not enabled: \
place 'p' holds 0 tokens, it needs 1
    """
    nets = [net] * len(record.segments) if isinstance(net, Net) else list(net)
    if len(nets) != len(record.segments):
        raise ReplayError(f"the record has {len(record.segments)} segments but {len(nets)} "
                          f"nets were given; give one net, or one per segment")
    step = 0
    marking = Marking()
    for index, (n, segment) in enumerate(zip(nets, record.segments, strict=True)):
        try:
            marking = n.initial if segment.start is None else n.marking(segment.start)
        except ValueError as error:
            raise ReplayError(f"segment {index} starts in a marking net {n.name!r} cannot "
                              f"hold: {error}", step=step) from None
        for name in segment.firings:
            try:
                marking = fire(n, marking, name)
            except FiringError as error:
                raise ReplayError(f"step {step} of the record: {error}", step=step,
                                  transition=name) from None
            except ValueError as error:
                raise ReplayError(f"step {step} of the record: {error}", step=step,
                                  transition=name) from None
            step += 1
        if segment.end is not None and n.describe_marking(marking) != dict(segment.end):
            raise ReplayError(f"segment {index} ends in {n.describe_marking(marking)} but the "
                              f"record says {dict(segment.end)}", step=step)
    return marking
