"""Fuzzing run records: random corruptions of a real record, in its JSON and in its bytes.

A record of a real run (three segments: the start and two graph changes) is corrupted by
hypothesis: JSON values replaced (by random values, or plausible ones: another transition
or place name, a count off by one), keys and elements dropped, added, duplicated or
swapped, values nested (a few levels, or thousands), the run cut short, bytes garbled,
inserted, cut out or cut off.
Loading and replaying the result either refuses it with a ``RecordError`` naming the file,
or, when the corrupted record is still a run of the nets, replays it; which of the two is
decided by an independent token game written here, so a corrupted record that replay
accepts is caught.

``FUZZ_EXAMPLES=N`` sets the number of examples (a campaign); with
``--hypothesis-show-statistics`` pytest prints the outcomes counted by ``event``.
"""

from __future__ import annotations

import functools
import json
import os
from collections.abc import Sequence
from typing import Any

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from petriflow.errors import RecordError
from petriflow.graph import Event, Graph, Input, Node, Output, slot
from petriflow.nets import Net
from petriflow.runtime import Record, Runtime, SimClock, replay
from tests.common_nodes import Collect, Counter

EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "60"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
SOURCE = "fuzzed-run.json"
NEST = "\x00nest\x00"  # stands for a deeply nested value until the JSON is written



class Halve(Node):
    x = Input(int)
    out = Output(int, emits="maybe")
    big = Event(int, triggered_by="process")

    def process(self, x: int) -> int | None:
        if x % 3 == 0:
            self.trigger("big", x)
        return x // 2 if x % 2 == 0 else None



class Ear(Node):
    @slot
    def hear(self, value: int) -> None: ...


def _graph(extra: bool) -> Graph:
    g = Graph("recorded", level="hfg")
    src, mid = g.add(Counter, "src"), g.add(Halve, "mid")
    g.connect(src.out, mid.x)
    g.connect(mid.out, g.add(Collect, "col").x)
    g.connect(mid.big, g.add(Ear, "ear").hear)
    if extra:
        g.connect(mid.out, g.add(Collect, "col2").x)
    return g


@functools.cache
def real_run() -> tuple[tuple[Net, ...], Record, dict[str, Any]]:
    """The nets, the record and its JSON document of a run with two graph changes."""
    rt = Runtime(_graph(False), seed=3, clock=SimClock())
    for extra in (True, False):
        rt.run(steps=20)
        rt.change(_graph(extra))
    rt.run(steps=20)
    record = rt.record
    if replay(rt.nets, record) != rt.marking or len(record.segments) != 3:
        raise AssertionError("the real run's record does not replay")
    return rt.nets, record, json.loads(record.to_json())


def expected_end(nets: Sequence[Net], record: Record) -> list[int] | None:
    """The final marking if ``record`` is a run of ``nets`` (``None`` if not), by a token
    game of its own: independent of :func:`replay` and of :func:`petriflow.nets.fire`."""
    if len(nets) != len(record.segments):
        return None
    counts: list[int] = []
    for net, segment in zip(nets, record.segments, strict=True):
        if segment.net != net.name:
            return None
        marks = (segment.start, segment.end)
        if any(m is not None and any(p not in net.place_index for p in m) for m in marks):
            return None
        if segment.start is None:
            counts = list(net.initial)
        else:
            counts = [segment.start.get(p.name, 0) for p in net.places]
        for name in segment.firings:
            t = net.transition_index.get(name)
            if t is None or any(counts[p] < w for p, w in (*net.pre[t], *net.read[t])):
                return None
            for p, w in net.pre[t]:
                counts[p] -= w
            for p, w in net.post[t]:
                counts[p] += w
        if segment.end is not None and counts != [segment.end.get(p.name, 0)
                                                  for p in net.places]:
            return None
    return counts


# -- corruptions --------------------------------------------------------------------------

def _paths(value: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every place in a JSON document: the paths of its values, the root included."""
    found = [path]
    if isinstance(value, dict):
        for k, v in value.items():
            found += _paths(v, (*path, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            found += _paths(v, (*path, i))
    return found


def _get(doc: Any, path: tuple[Any, ...]) -> Any:
    for step in path:
        doc = doc[step]
    return doc


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=6),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner,
                                                                 max_size=3),
    max_leaves=6)


@st.composite
def replacements(draw: st.DrawFn, old: Any) -> Any:
    """A value to put where ``old`` was: random, or plausible for a record."""
    nets, _, _ = real_run()
    names = sorted({t.name for n in nets for t in n.transitions} |
                   {p.name for n in nets for p in n.places})
    plausible = [st.sampled_from(names), st.sampled_from(["start", "change",
                                                          "reset-activity", "recorded"]),
                 st.sampled_from([[], {}, 0, 1, -1, "", None])]
    if isinstance(old, int) and not isinstance(old, bool):
        plausible.append(st.sampled_from([old - 1, old + 1, 2**64, float(old), str(old)]))
    if isinstance(old, str):
        plausible.append(st.sampled_from([old + "x", old[:-1], old.upper(), [old], old * 2]))
    return draw(st.one_of(JSON_VALUES, *plausible))


@st.composite
def corrupted_documents(draw: st.DrawFn) -> Any:
    """The real record's document with one to three changes to its values."""
    _, _, original = real_run()
    doc = json.loads(json.dumps(original))
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["replace", "replace", "drop", "nest", "deep", "add",
                                   "duplicate", "swap", "cut-run"]))
        segments = doc.get("segments") if isinstance(doc, dict) else None
        if op == "cut-run" and isinstance(segments, list) and segments and \
                isinstance(segments[-1], dict) and isinstance(segments[-1].get("firings"), list):
            # the record of a run cut short: its last segment a prefix, its end unknown
            last = segments[-1]
            del last["firings"][draw(st.integers(0, len(last["firings"]))):]
            last["end"] = None
            continue
        paths = _paths(doc)
        if op == "add":
            paths = [p for p in paths if isinstance(_get(doc, p), dict)]
        elif op in ("duplicate", "swap"):
            paths = [p for p in paths if isinstance(_get(doc, p), list) and _get(doc, p)]
        elif op == "drop":
            paths = [p for p in paths if p]
        if not paths:
            continue
        path = draw(st.sampled_from(paths))
        old = _get(doc, path)
        if op == "add":
            old[draw(st.sampled_from(["extra", "net", "firings", "", "Format"]))] = \
                draw(JSON_VALUES)
        elif op in ("duplicate", "swap"):
            i, j = draw(st.integers(0, len(old) - 1)), draw(st.integers(0, len(old) - 1))
            if op == "duplicate":
                old.insert(i, old[j])
            else:
                old[i], old[j] = old[j], old[i]
        elif op == "drop":
            del _get(doc, path[:-1])[path[-1]]
        else:
            if op == "replace":
                new = draw(replacements(old))
            elif op == "nest":
                new = draw(st.sampled_from([[old], {"value": old}, [[old]]]))
            else:
                new = NEST
            if not path:
                doc = new
            else:
                _get(doc, path[:-1])[path[-1]] = new
    return doc


def _text(doc: Any, depth: int) -> bytes:
    text = json.dumps(doc, ensure_ascii=False)
    nested = "[" * depth + "1" + "]" * depth
    return text.replace(json.dumps(NEST), nested).encode("utf-8", errors="surrogatepass")


@st.composite
def corrupted_bytes(draw: st.DrawFn) -> bytes:
    """The real record's file with bytes garbled, inserted, cut or cut off."""
    _, record, _ = real_run()
    data = bytearray(record.to_json().encode("utf-8"))
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["garble", "insert", "cut", "truncate", "bom", "latin-1"]))
        i = draw(st.integers(0, len(data)))
        if op == "garble" and i < len(data):
            data[i] = draw(st.integers(0, 255))
        elif op == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=4))
        elif op == "cut":
            del data[i:i + draw(st.integers(1, 40))]
        elif op == "truncate":
            del data[i:]
        elif op == "bom":
            data[0:0] = b"\xef\xbb\xbf"
        elif op == "latin-1":
            data = bytearray(bytes(data).decode("utf-8", errors="replace")
                             .encode("latin-1", errors="replace"))
    return bytes(data)


@st.composite
def corrupted_records(draw: st.DrawFn) -> bytes:
    if draw(st.booleans()):
        return _text(draw(corrupted_documents()), draw(st.sampled_from([3, 50, 100_000])))
    return draw(corrupted_bytes())


@FUZZ
@given(corrupted_records())
def test_a_corrupted_record_is_refused_or_is_still_a_run(data: bytes) -> None:
    nets, original, _ = real_run()
    try:
        record = Record.from_json(data, source=SOURCE)
    except RecordError as error:
        event("refused by load")
        assert error.file == SOURCE and str(error).startswith(f"{SOURCE}: ")
        return
    expected = expected_end(nets, record)
    try:
        final = replay(nets, record)
    except RecordError as error:
        event("refused by replay")
        assert expected is None, f"replay refused a run of the nets: {error}"
        assert error.file == SOURCE and error.element is not None
        assert str(error).startswith(f"{SOURCE}: ")
        return
    assert expected is not None, "replay accepted a record that is no run of the nets"
    assert list(final) == expected
    event("replays, unchanged" if record == original else "replays, still a run")
