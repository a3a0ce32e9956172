"""Random command lines through ``petriflow.cli.main``: every one ends in exit 0, 1, 2 or 3,
nothing escapes, and bad input never shows petriflow's own traceback (petriflow/cli)."""

from __future__ import annotations

import itertools
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from petriflow.nets import Net
from petriflow.nets.pnml import to_pnml
from tests.fuzz.strategies import (
    cli_arguments,
    examples,
    graph_file_sources,
    mapping_texts,
    outcome_of_main,
    pnml_documents,
    record,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
_counter = itertools.count()
#: Inputs that every command reads (so that the options, not the file, decide).
_GOOD = {"toggle.pnml", "unbounded.pnml", "figure_3_17.py", "pipeline.py", "hybrid.py",
         "map.toml", "flaky.py"}


#: Graphs whose node code fails or exits, for ``run``.  (Node faults as such are the
#: runtime's tests: tests/runtime.)
FLAKY = """
from petriflow import Graph, node

@node
def src() -> int:
    return 1

@node
def fails(x: int) -> int:
    raise ValueError("node fails")

@node
def exits(x: int) -> None:
    import sys
    sys.exit(3)

graph = Graph("flaky")
s = graph.add(src, "s")
graph.connect(s.out, graph.add(fails, "f").x)
graph2 = Graph("exiting")
graphs = [graph2]
graph2.connect(graph2.add(src, "s").out, graph2.add(exits, "e").x)
"""


@pytest.fixture(scope="module")
def inputs() -> Iterator[tuple[Path, list[str]]]:
    """A folder of inputs of every kind, good and bad, and the names of the files in it."""
    folder = Path(tempfile.mkdtemp(prefix="petriflow-fuzz-"))
    toggle = Net.from_arcs(pre={"on": ["off"]}, post={"on": ["lit"]}, initial={"off": 1},
                           name="a/b")
    unbounded = Net.from_arcs(pre={"t": ["p"]}, post={"t": {"p": 2}}, initial={"p": 1})
    (folder / "toggle.pnml").write_text(to_pnml(toggle), encoding="utf-8")
    (folder / "unbounded.pnml").write_text(to_pnml(unbounded), encoding="utf-8")
    (folder / "latin.pnml").write_bytes(to_pnml(toggle).encode("utf-8") + b"\xe9")
    for name in ("figure_3_17.py", "pipeline.py", "hybrid.py"):
        shutil.copy(EXAMPLES / name, folder / name)
    (folder / "map.toml").write_text("[labels.up]\na = 'x:y'\nb = 'x:z'\n", encoding="utf-8")
    (folder / "bad.toml").write_bytes(b"\xff\xfe[labels]")
    (folder / "exits.py").write_text("import sys\nsys.exit(0)\n", encoding="utf-8")
    (folder / "flaky.py").write_text(FLAKY, encoding="utf-8")
    (folder / "folder.pnml").mkdir()
    files = [str(p) for p in sorted(folder.iterdir())] + [str(folder / "missing.py"),
                                                          str(folder / "x.txt"), "-", ""]
    yield folder, files
    shutil.rmtree(folder)


@st.composite
def _command_lines(draw: st.DrawFn, folder: Path, files: list[str]) -> list[str]:
    fresh = []
    kind = draw(st.sampled_from(["fixed", "pnml", "graph", "mapping"]))
    if kind == "pnml":
        path = folder / f"drawn{next(_counter)}.pnml"
        path.write_bytes(draw(pnml_documents))
        fresh.append(str(path))
    elif kind == "graph":
        path = folder / f"drawn{next(_counter)}.py"
        path.write_bytes(draw(graph_file_sources()))
        fresh.append(str(path))
    elif kind == "mapping":
        suffix, data = draw(mapping_texts())
        path = folder / f"drawn{next(_counter)}{suffix}"
        path.write_bytes(data)
        fresh.append(str(path))
    out = folder / "out"
    good = [f for f in files if Path(f).name in _GOOD]
    return draw(cli_arguments(fresh * 4 + good * 3 + files,
                              lambda suffix: str(out / f"o{suffix}")))


@settings(max_examples=examples(60), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_random_command_lines_end_in_an_exit_status(inputs: tuple[Path, list[str]],
                                                    data: st.DataObject) -> None:
    folder, files = inputs
    (folder / "out").mkdir(exist_ok=True)
    argv = data.draw(_command_lines(folder, files))
    record(f"cli {argv[0]}", outcome_of_main(argv), argv)
    # what a command writes goes under out/ (its -o, --render-trace, --record, --plot)
    stray = {p.name for p in folder.iterdir()} - {Path(f).name for f in files} - {"out"}
    assert all(name.startswith("drawn") for name in stray), stray
