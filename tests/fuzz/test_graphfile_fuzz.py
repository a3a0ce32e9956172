"""Graph files that raise, exit, interrupt or recurse end every command with exit 2 and
their own traceback, never petriflow's (petriflow/graph/_load.py, petriflow/cli)."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from petriflow.errors import PetriflowError
from petriflow.graph import load_graphs
from tests.fuzz.strategies import examples, graph_file_sources, outcome_of_main, record


def load_outcome(path: Path) -> str:
    try:
        load_graphs(path)
    except PetriflowError as error:
        return "bad message" if "\n" in str(error) else "refused"
    except BaseException as error:
        return f"crash: {type(error).__name__}"
    return "ok"


@settings(max_examples=examples(60), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(graph_file_sources(), st.sampled_from([["info"], ["check", "--max-states", "2000"],
                                              ["export", "--pnml", "-o", "-"],
                                              ["run", "--steps", "20", "--sim-clock"]]))
def test_misbehaving_graph_files_are_bad_input(source: bytes, command: list[str]) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder, "fuzzed_graph.py")
        path.write_bytes(source)
        record("graph file (load_graphs)", load_outcome(path), source)
        record(f"graph file ({command[0]})",
               outcome_of_main([command[0], str(path), *command[1:]]), (source, command))
        # nothing but the input: no bytecode cache, no stray output
        assert [p.name for p in Path(folder).iterdir()] == ["fuzzed_graph.py"]
