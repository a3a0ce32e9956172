"""Broken mapping files of ``petriflow equiv`` are refused in one line (petriflow/equiv/)."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings

from petriflow.equiv import load_mapping
from petriflow.errors import CheckError
from tests.fuzz.strategies import examples, mapping_texts, record


def mapping_outcome(suffix: str, data: bytes) -> str:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder, f"map{suffix}")
        path.write_bytes(data)
        try:
            load_mapping(path)
        except CheckError as error:
            text = str(error)
            if "\n" in text or str(path) not in text or len(text) > 600:
                return "bad message"
            return "refused"
        except BaseException as error:
            return f"crash: {type(error).__name__}"
    return "ok"


@settings(max_examples=examples(150), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(mapping_texts())
def test_mapping_files_are_read_or_refused_in_one_line(file: tuple[str, bytes]) -> None:
    record("mapping", mapping_outcome(*file), file)
