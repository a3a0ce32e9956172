"""What the record holds: a segment of firings per net, in memory or streamed to a file.

A run's record starts a segment when the runtime is made, after each graph change and after
a reset of activity (a change made outside the token game); :attr:`Runtime.record` and
:attr:`Runtime.nets` give the segments and the net each was fired on.
"""

from __future__ import annotations

from collections.abc import Mapping

from petriflow.errors import RunError
from petriflow.nets import Net
from petriflow.runtime._record import Record, Segment
from petriflow.runtime._state import State
from petriflow.runtime._stream import RecordFile

__all__ = ["Recording"]


class Recording(State):
    """The record's segments (see the module)."""

    def _begin_segment(self, start: Mapping[str, int] | None, reason: str) -> None:
        self._firings = []
        if self._sink is not None:
            self._sink.begin(self.net, start, reason)
            self._firings = self._sink
        self._segment_start = start
        self._segment_reason = reason
        self._segment_net = self.net

    def _end_segment(self) -> None:
        if self._sink is not None:
            self._sink.end(self._segment_net.describe_marking(self._marks),
                           [str(i) for i in self._incidents])
        else:
            self._segments.append(self._current_segment())

    def _current_segment(self) -> Segment:
        names, firings = self._segment_net.transitions, self._firings
        if not isinstance(firings, list):
            raise AssertionError("a streamed record keeps no segment in memory")
        return Segment(self._segment_net.name, tuple(names[t].name for t in firings),
                       self._segment_start, self._segment_net.describe_marking(self._marks),
                       self._segment_reason)

    @property
    def record(self) -> Record | RecordFile:
        """The run so far as a :class:`Record` (segments of firing names), or for a record
        streamed to a file, that file (:class:`~petriflow.runtime.RecordFile`) as it is
        now."""
        if not self.recording:
            raise RunError(f"the runtime of {self.graph.name!r} was made with record=False")
        if self._sink is not None:
            return self._sink.snapshot(self._segment_net.describe_marking(self._marks),
                                       [str(i) for i in self._incidents])
        segments = [*self._segments, self._current_segment()]
        return Record(tuple(segments), tuple(str(i) for i in self._incidents))

    @property
    def nets(self) -> tuple[Net, ...]:
        """The net of each segment of :attr:`record` (one per graph change), for
        :func:`~petriflow.runtime.replay`."""
        return (*self._nets, self._segment_net)
