"""petriflow.graph._load (named apart from any tests/cli/test_load.py)."""

from __future__ import annotations

import re
import signal
import sys
import textwrap
from pathlib import Path

import pytest

from petriflow.errors import GraphError, GraphFileError
from petriflow.graph import Graph, load_graph_file, load_graphs

REPO = Path(__file__).resolve().parents[2]

HEADER = """
from petriflow import Graph, Node, Output, Input, graph_factory, node
from tests.common_nodes import sink, src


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


# -- the file's own code: whatever it raises or does is its error, named, with its traceback --


@pytest.mark.parametrize(("body", "element", "message"), [
    ("import sys\nsys.exit(3)", "import",
     r"\(line \d+\): SystemExit: the file exits \(sys.exit\(3\)\); a graph file"),
    ("raise SystemExit('bye')", "import", r"SystemExit: the file exits \(sys.exit\('bye'\)\)"),
    ("raise KeyboardInterrupt", "import", r"\(line \d+\): KeyboardInterrupt$"),
    ("raise ValueError('first line\\nsecond line')", "import",
     r"ValueError: first line \.\.\.$"),
    ("raise ValueError('x' * 5000)", "import", r"ValueError: x{200} \.\.\.$"),
    ("class Loud(Exception):\n    def __str__(self):\n        raise RuntimeError\n"
     "raise Loud()", "import", r"Loud: \(its message cannot be printed\)"),
    ("@graph_factory\ndef g():\n    raise RuntimeError('boom')", "g()",
     r"graph factory g\(\) failed \(line \d+\): RuntimeError: boom"),
    ("@graph_factory\ndef g():\n    return g()", "g()",
     r"graph factory g\(\) failed \(line \d+\): RecursionError"),
    ("@graph_factory\ndef g():\n    raise SystemExit(0)", "g()",
     r"graph factory g\(\) failed .*SystemExit: the file exits \(sys.exit\(0\)\)"),
    ("class Bad(dict):\n    def items(self):\n        raise OSError('no')\ngraphs = Bad()",
     "graphs", r"reading 'graphs' failed \(line \d+\): OSError: no"),
])
def test_the_files_own_failures_are_graph_file_errors(tmp_path: Path, body: str, element: str,
                                                      message: str) -> None:
    path = _file(tmp_path, body)
    with pytest.raises(GraphFileError, match=message) as info:
        load_graphs(path)
    error = info.value
    assert "\n" not in str(error) and error.file == str(path) and error.element == element
    shown = error.source_traceback
    assert shown is not None and shown.startswith("Traceback (most recent call last):\n")
    assert f'File "{path}"' in shown
    # the file's frames, as Python shows them; none of the loader's or importlib's
    assert "_load.py" not in shown and "<frozen" not in shown and "importlib" not in shown


def test_a_syntax_error_shows_the_line_as_python_does(tmp_path: Path) -> None:
    path = _file(tmp_path, "def broken(:\n    pass")
    with pytest.raises(GraphFileError) as info:
        load_graphs(path)
    shown = info.value.source_traceback
    assert shown is not None and shown.startswith(f'  File "{path}", line ')
    assert shown.endswith("SyntaxError: invalid syntax\n") and "def broken(:" in shown


@pytest.mark.parametrize(("signature", "shown"), [("x", "(x)"), ("*, level", "(*, level)")])
def test_a_factory_that_needs_arguments_is_refused(tmp_path: Path, signature: str,
                                                   shown: str) -> None:
    path = _file(tmp_path, f"@graph_factory\ndef g({signature}):\n    return chain('g')")
    with pytest.raises(GraphFileError, match=re.escape(f"graph factory g{shown} needs "
                                                       f"arguments")) as info:
        load_graphs(path)
    assert info.value.element == "g()"


def test_a_factory_may_assign_globals(tmp_path: Path) -> None:
    path = _file(tmp_path, """
        @graph_factory
        def g():
            global later
            later = 1
            return chain("g")
    """)
    assert [name for name, _ in load_graphs(path)] == ["g"]


def test_an_object_that_answers_every_attribute_is_no_factory(tmp_path: Path) -> None:
    path = _file(tmp_path, """
        class Anything:
            def __getattr__(self, name):
                raise RuntimeError(name)
            def __call__(self):
                raise AssertionError("called")
        thing = Anything()
        graph = chain("g")
    """)
    assert [name for name, _ in load_graphs(path)] == ["g"]


def test_a_real_interrupt_passes_on(tmp_path: Path) -> None:
    path = _file(tmp_path, """
        import os, signal, time
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(5)
    """)
    with pytest.raises(KeyboardInterrupt):
        load_graphs(path)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_loading_writes_no_bytecode_beside_the_file(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "dont_write_bytecode", False)
    (tmp_path / "helpers_for_bytecode.py").write_text("NAME = 'n'\n")
    load_graphs(_file(tmp_path, "from helpers_for_bytecode import NAME\ngraph = chain(NAME)"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["graphs.py",
                                                          "helpers_for_bytecode.py"]
    assert sys.dont_write_bytecode is False and str(tmp_path) not in sys.path
