"""Run records: segments, JSON round trips, and the replay conformance check."""

from __future__ import annotations

from pathlib import Path

import pytest

from petriflow.errors import ReplayError
from petriflow.nets import Net
from petriflow.runtime import Record, Segment, load_record, replay, save_record

NET = Net.from_arcs(pre={"go": ["a"], "back": ["b"]}, post={"go": ["b"], "back": ["a"]},
                    initial={"a": 1})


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
    with pytest.raises(ReplayError, match="not a petriflow run record: format is 'other'"):
        load_record(path)
    path.write_text("[1, 2")
    with pytest.raises(ReplayError, match="not a petriflow run record"):
        load_record(path)
