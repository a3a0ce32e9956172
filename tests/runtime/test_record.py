"""Run records: segments, JSON round trips, and the replay conformance check."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from petriflow.errors import RecordError, ReplayError
from petriflow.nets import Net
from petriflow.runtime import Record, Segment, load_record, replay, save_record

NET = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
                    initial={"a": 1}, name="flip")


def test_a_firing_sequence_replays_to_its_final_marking() -> None:
    record = Record((Segment("flip", ("go", "back", "go"), end={"b": 1}),))
    assert NET.describe_marking(replay(NET, record)) == {"b": 1}


def test_a_firing_the_net_does_not_enable_names_the_step_and_transition() -> None:
    record = Record((Segment("flip", ("go", "back", "back")),))
    with pytest.raises(ReplayError, match="step 2 of the record: transition 'back'") as info:
        replay(NET, record)
    assert (info.value.step, info.value.transition) == (2, "back")
    with pytest.raises(ReplayError, match=r"step 0 of the record: .*'jump'"):
        replay(NET, Record((Segment("flip", ("jump",)),)))


def test_segments_start_from_their_carried_over_marking_and_must_end_as_recorded() -> None:
    record = Record((Segment("flip", ("go",), end={"b": 1}),
                     Segment("flip", ("go",), start={"a": 1}, end={"b": 1}, reason="change")))
    assert NET.describe_marking(replay(NET, record)) == {"b": 1}
    assert replay([NET, NET], record) == NET.marking({"b": 1})
    wrong_end = Record((Segment("flip", ("go",), end={"a": 1}),))
    with pytest.raises(ReplayError, match=r"ends in .*'b': 1.*record says .*'a': 1"):
        replay(NET, wrong_end)
    with pytest.raises(ReplayError, match="2 segments but 1 nets"):
        replay([NET], record)
    with pytest.raises(ReplayError, match="segment 0 starts in a marking"):
        replay(NET, Record((Segment("flip", (), start={"nowhere": 1}),)))


def test_records_round_trip_through_json_files(tmp_path: Path) -> None:
    record = Record((Segment("flip", ("go", "back"), None, {"a": 1}),
                     Segment("flip", ("go",), {"a": 1}, {"b": 1}, "reset-activity")),
                    ("step 3: node-error in node 'x': boom (disabled)",))
    path = tmp_path / "run.json"
    save_record(record, path)
    again = load_record(path)
    assert again == record and again.firings == ("go", "back", "go")
    path.write_text("{\"format\": \"other\"}")
    with pytest.raises(RecordError, match="not a petriflow run record: format is 'other'"):
        load_record(path)
    path.write_text("[1, 2")
    with pytest.raises(RecordError, match="not a petriflow run record") as info:
        load_record(path)
    assert info.value.file == str(path) and str(info.value).startswith(f"{path}: ")


# -- records that are not records: each refused with a RecordError naming file and part ----

def _document(**changes: object) -> dict[str, object]:
    """A good record document of NET, with ``changes`` to its first segment (or, for the
    keys of the document itself, to the document)."""
    segment: dict[str, object] = {"net": "flip", "reason": "start", "firings": ["go", "back"],
                                  "start": None, "end": {"a": 1}}
    doc: dict[str, object] = {"format": "petriflow-record/1", "segments": [segment],
                              "incidents": []}
    for key, value in changes.items():
        (doc if key in doc else segment)[key] = value
    return doc


def _load(tmp_path: Path, content: str | bytes) -> Record:
    path = tmp_path / "run.json"
    if isinstance(content, str):
        path.write_text(content, encoding="utf-8")
    else:
        path.write_bytes(content)
    return load_record(path)


def test_a_good_document_loads_and_replays(tmp_path: Path) -> None:
    record = _load(tmp_path, json.dumps(_document()))
    assert record.source == str(tmp_path / "run.json")
    assert replay(NET, record) == NET.marking({"a": 1})


@pytest.mark.parametrize(("changes", "element", "message"), [
    ({"firings": 7}, "segments[0].firings", "is 7; firings are a list of transition names"),
    ({"firings": "go"}, "segments[0].firings", "is 'go'; firings are a list"),
    ({"firings": ["go", 1]}, "segments[0].firings[1]", "is 1; a firing is a transition name"),
    ({"firings": ["go", ["back"]]}, "segments[0].firings[1]", "is a list; a firing is"),
    ({"firings": [0]}, "segments[0].firings[0]", "is 0"),  # not a transition index
    ({"net": None}, "segments[0].net", "is null; a net is named by a string"),
    ({"reason": "magic"}, "segments[0].reason", "is 'magic'; a segment begins for one of: "
                                                "start, change, reset-activity"),
    ({"start": [1]}, "segments[0].start", "is a list; a marking is {place: tokens} or null"),
    ({"end": {"a": -1}}, "segments[0].end['a']", "is -1; token counts are integers >= 0"),
    ({"end": {"a": True}}, "segments[0].end['a']", "is true"),
    ({"end": {"a": 1.0}}, "segments[0].end['a']", "is 1.0"),
    ({"segments": []}, "segments", "is an empty list; a record holds at least one segment"),
    ({"segments": {"0": {}}}, "segments", "is an object; segments are a list"),
    ({"segments": [[]]}, "segments[0]", "is a list; expected an object with keys net, reason"),
    ({"incidents": "none"}, "incidents", "is 'none'; incidents are a list of lines"),
    ({"incidents": [3]}, "incidents[0]", "is 3; an incident is a line of text"),
    ({"format": "petriflow-record/2"}, "format", "is 'petriflow-record/2', expected "
                                                 "'petriflow-record/1'"),
    ({"extra": 1}, "segments[0]", "has key 'extra', which a record does not use"),
])
def test_a_document_of_the_wrong_shape_is_refused_naming_file_and_element(
        tmp_path: Path, changes: dict[str, object], element: str, message: str) -> None:
    with pytest.raises(RecordError) as info:
        _load(tmp_path, json.dumps(_document(**changes)))
    assert (info.value.file, info.value.element) == (str(tmp_path / "run.json"), element)
    assert str(info.value).startswith(f"{tmp_path / 'run.json'}: not a petriflow run record: "
                                      f"{element} {message}")


def test_a_missing_key_is_named(tmp_path: Path) -> None:
    doc = _document()
    del doc["incidents"]
    with pytest.raises(RecordError, match=r"the document has no key 'incidents'; it needs: "
                                          r"format, segments, incidents"):
        _load(tmp_path, json.dumps(doc))
    doc = _document()
    del doc["segments"][0]["end"]  # type: ignore[index]
    with pytest.raises(RecordError, match=r"segments\[0\] has no key 'end'"):
        _load(tmp_path, json.dumps(doc))


def test_bytes_that_are_not_a_record_are_refused(tmp_path: Path) -> None:
    text = json.dumps(_document())
    cases = {
        "byte 3 is not UTF-8": b'{"f\xff": 1}',
        "nested too deeply": "[" * 100_000 + "]" * 100_000,
        "not JSON": text[: len(text) // 2],
        "not JSON (Exceeds": f'{{"format": {"9" * 5000}}}',
        "the document is a list": "[1, 2]",
        "the document is null": "null",
    }
    for message, content in cases.items():
        with pytest.raises(RecordError, match=re.escape(message)) as info:
            _load(tmp_path, content)
        assert info.value.file == str(tmp_path / "run.json")
        assert str(info.value).startswith(f"{tmp_path / 'run.json'}: not a petriflow run record")


def test_a_record_of_no_segments_is_no_record() -> None:
    with pytest.raises(RecordError, match="a record has no segments"):
        Record(())
    with pytest.raises(RecordError, match=r"segments\[0\] is 'go', not a Segment"):
        Record(("go",))  # type: ignore[arg-type]
    with pytest.raises(RecordError, match="firings is 'go'; firings are a list"):
        Segment("flip", "go")  # type: ignore[arg-type]
    with pytest.raises(RecordError, match=r"firings\[0\] is 3"):
        Segment("flip", (3,))  # type: ignore[arg-type]


def test_a_record_that_names_what_its_net_does_not_have_is_refused_by_replay(
        tmp_path: Path) -> None:
    path = tmp_path / "run.json"
    cases: dict[str, tuple[Record, str]] = {
        "segment 0 is a run of net 'other', but net 'flip' was given for it":
            (Record((Segment("other", ("go",)),)), "segments[0].net"),
        "step 1 of the record: net 'flip' has no transition 'jump'":
            (Record((Segment("flip", ("go", "jump")),)), "segments[0].firings[1]"),
        "segment 1 ends in a marking net 'flip' cannot hold":
            (Record((Segment("flip", ("go",)), Segment("flip", (), {"b": 1}, {"c": 1},
                                                        "change"))), "segments[1].end"),
        "segment 0 starts in a marking net 'flip' cannot hold":
            (Record((Segment("flip", (), {"z": 1}),)), "segments[0].start"),
    }
    for message, (record, element) in cases.items():
        save_record(record, path)
        with pytest.raises(ReplayError) as info:
            replay(NET, load_record(path))
        assert message in str(info.value) and str(info.value).startswith(f"{path}: ")
        assert (info.value.file, info.value.element) == (str(path), element)
        assert isinstance(info.value, RecordError)
    with pytest.raises(RecordError, match="replay needs a Record, got 'flip'"):
        replay(NET, "flip")  # type: ignore[arg-type]
    with pytest.raises(RecordError, match="replay needs a Net or a sequence of Nets"):
        replay("flip", Record((Segment("flip", ()),)))  # type: ignore[arg-type]
