"""Graphs, nets and check results in a notebook (``_repr_*_``), and the trace drawing."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from petriflow.check import check_deadlock
from petriflow.compile import compile_graph
from petriflow.graph import Graph, load_graphs
from petriflow.nets import Net
from tests.conftest import NO_DOT, REPO_ROOT

HAS_DOT = shutil.which("dot") is not None
FIG = REPO_ROOT / "examples" / "figure_3_17.py"


def _figure() -> Graph:
    ((_, graph),) = load_graphs(FIG)
    return graph


def _no_dot(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # an empty folder: no dot to be found


@pytest.mark.skipif(not HAS_DOT, reason=NO_DOT)
def test_a_graph_shows_its_drawing_with_ports_and_legend() -> None:
    graph = _figure()
    svg = graph._repr_svg_()
    assert svg is not None and svg.lstrip().startswith("<?xml")
    for text in (">relay<", ">join<", ">legend<", ">x<", ">out<"):
        assert text in svg, text
    bundle = graph._repr_mimebundle_()
    assert set(bundle) == {"image/svg+xml", "text/plain"}
    assert "node relay" in bundle["text/plain"]


@pytest.mark.skipif(not HAS_DOT, reason=NO_DOT)
def test_a_net_shows_its_drawing_with_its_key() -> None:
    net = compile_graph(_figure())
    svg = net._repr_svg_()
    assert svg is not None and ">key<" in svg and "relay" in svg
    assert net._repr_mimebundle_()["text/plain"] == repr(net)


def test_without_dot_the_text_says_so(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    _no_dot(monkeypatch, tmp_path)
    graph = _figure()
    assert graph._repr_svg_() is None
    text = graph._repr_mimebundle_()["text/plain"]
    assert text.startswith("Graph('figure_3_17'") and "split.b->join.y" in text
    assert "Graphviz's 'dot' program is not on PATH" in text
    net = Net.from_arcs(pre={"t": ["p"]}, initial={"p": 1})
    assert net._repr_svg_() is None
    assert "not on PATH" in net._repr_mimebundle_()["text/plain"]
    html = check_deadlock(net)._repr_html_()
    assert "violated" in html and "not on PATH" in html and "<svg" not in html


def test_a_graph_being_built_says_why_it_is_not_drawn() -> None:
    from petriflow.graph import node

    @node
    def sink(x: int) -> None: ...

    g = Graph("open")
    g.add(sink, "k")
    text = g._repr_mimebundle_()["text/plain"]
    assert "not drawn" in text and "input k.x is not optional" in text


def test_a_violation_shows_its_trace_and_dead_marking_in_graph_terms() -> None:
    net = compile_graph(_figure(), colours=True, pruning={"relay": True})
    result = check_deadlock(net)
    html = result._repr_html_()
    assert re.search(r"<b>deadlock</b> <b style='color:#c0392b'>violated</b>", html)
    assert "the trace, 16 steps" in html
    assert "relay dropped the ⊥ (pruning): nothing goes down-stream" in html
    assert "node join holds its lock and waits for input on relay.out-&gt;join.x" in html
    if HAS_DOT:
        assert "<details><summary>drawing of the dead marking</summary><svg" in html


def test_holding_results_show_the_verdict_only() -> None:
    net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["p"]}, initial={"p": 1})
    html = check_deadlock(net)._repr_html_()
    assert "holds" in html and "<ol>" not in html


def test_nothing_of_the_display_is_imported_with_petriflow() -> None:
    code = ("import sys, petriflow, petriflow.graph, petriflow.check, petriflow.nets; "
            "print('petriflow._display' in sys.modules, 'petriflow.graph.render' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=REPO_ROOT, check=True).stdout
    assert out.split() == ["False", "False"]


@pytest.mark.skipif(not HAS_DOT, reason=NO_DOT)
def test_the_rendered_trace_has_a_caption_and_its_waiting_elements_in_red(
        tmp_path: Path) -> None:
    from petriflow.cli import main

    out = tmp_path / "dead.svg"
    assert main(["check", str(FIG), "--prune", "relay", "--property", "deadlock",
                 "--render-trace", str(out)]) == 1
    svg = out.read_text(encoding="utf-8")
    assert ("figure_3_17: deadlock violated after 16 steps; the dead marking, its waiting "
            "elements in red") in svg
    assert ">key<" in svg

    def stroke(cluster: str) -> str:
        found = re.search(rf"<title>cluster_{re.escape(cluster)}</title>\s*<path [^>]*"
                          rf'stroke="([^"]+)"', svg)
        assert found is not None, cluster
        return found.group(1)

    for waiting in ("join", "relay", "split", "split.b&#45;&gt;join.y"):
        assert stroke(waiting) == "#c0392b", waiting
    assert stroke("relay.out&#45;&gt;join.x") != "#c0392b"
