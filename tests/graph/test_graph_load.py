"""petriflow.graph._load (named apart from any tests/cli/test_load.py)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from petriflow.errors import GraphError, GraphFileError
from petriflow.graph import Graph, load_graph_file, load_graphs

REPO = Path(__file__).resolve().parents[2]

HEADER = """
from petriflow import Graph, Node, Output, Input, graph_factory, node

@node
def src() -> int: ...

@node
def sink(x: int) -> None: ...

def chain(name):
    g = Graph(name)
    g.connect(g.add(src, "s").out, g.add(sink, "d").x)
    return g
"""


def _file(tmp_path: Path, body: str, name: str = "graphs.py") -> Path:
    path = tmp_path / name
    path.write_text(HEADER + textwrap.dedent(body))
    return path


def test_graph_graphs_and_factories_in_order(tmp_path: Path) -> None:
    path = _file(tmp_path, """
        graph = chain("main")
        graphs = [graph, chain("second")]

        @graph_factory
        def third():
            return chain("third")
    """)
    found = load_graphs(path)
    assert [name for name, _ in found] == ["main", "second", "third"]
    assert all(isinstance(g, Graph) for _, g in found)


def test_a_dict_names_its_graphs(tmp_path: Path) -> None:
    found = load_graphs(_file(tmp_path, 'graphs = {"fast": chain("a"), "slow": chain("b")}'))
    assert [(name, g.name) for name, g in found] == [("fast", "a"), ("slow", "b")]


def test_the_file_may_import_its_neighbours(tmp_path: Path) -> None:
    (tmp_path / "helpers_for_graphs.py").write_text("NAME = 'from_neighbour'\n")
    found = load_graphs(_file(tmp_path, """
        from helpers_for_graphs import NAME
        graph = chain(NAME)
    """))
    assert found[0][0] == "from_neighbour"


@pytest.mark.parametrize(("body", "message"), [
    ("x = 1", "defines no graph; give it a module-level 'graph' or 'graphs'"),
    ("graph = 3", "'graph' is int, not a Graph"),
    ("graphs = chain('a')", "'graphs' is Graph; give a list, tuple or dict"),
    ("graphs = [chain('a'), 'b']", "graphs\\[1\\] is str, not a Graph"),
    ("graph = undefined_name", r"\(line \d+\): NameError: name 'undefined_name'"),
    ("def broken(:\n    pass", "SyntaxError"),
])
def test_bad_files_give_one_line_errors(tmp_path: Path, body: str, message: str) -> None:
    path = _file(tmp_path, body)
    with pytest.raises(GraphFileError, match=message) as info:
        load_graphs(path)
    assert "\n" not in str(info.value) and info.value.file == str(path)


def test_graph_errors_pass_through(tmp_path: Path) -> None:
    path = _file(tmp_path, """
        graph = chain("g")
        graph.add(src, "s")
    """)
    with pytest.raises(GraphError) as info:
        load_graphs(path)
    assert info.value.rule == "duplicate-id"


def test_a_missing_file(tmp_path: Path) -> None:
    with pytest.raises(GraphFileError, match="no such file"):
        load_graphs(tmp_path / "nope.py")


def test_the_example_file_loads_and_compiles() -> None:
    from petriflow import compile_graph

    [(name, g)] = load_graphs(REPO / "examples" / "patsy.py")
    assert name == "patsy" and g.level == "afg"
    net = compile_graph(g, colours=True)
    assert "planner/active" in net.place_index


def test_one_import_gives_graphs_fsms_and_namespace(tmp_path: Path) -> None:
    path = _file(tmp_path, """
        imports = []
        imports.append(1)
        graphs = [chain("a"), chain("b")]
        machine = object()  # the commands that read fsms check what they hold
        fsms = {"a": machine}
    """)
    file = load_graph_file(path)
    assert [n for n, _ in file.graphs] == ["a", "b"]
    assert file.graph("b").name == "b" and file.fsms["a"] is file.namespace["machine"]
    assert file.namespace["imports"] == [1]  # imported once
    with pytest.raises(GraphFileError, match=r"defines 2 graphs \(a, b\); choose one"):
        file.graph()
    with pytest.raises(GraphFileError, match="has no graph 'c'; it defines: a, b"):
        file.graph("c")


def test_fsms_must_be_a_mapping(tmp_path: Path) -> None:
    path = _file(tmp_path, """
        graph = chain("a")
        fsms = ["not", "a", "dict"]
    """)
    with pytest.raises(GraphFileError, match="'fsms' is list; give a dict"):
        load_graph_file(path)
