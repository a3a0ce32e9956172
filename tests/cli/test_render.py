"""Tests of ``petriflow render`` (petriflow/cli/_render.py), through ``petriflow.cli.main``."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from petriflow.cli import main
from petriflow.nets import NetBuilder
from petriflow.nets.pnml import read_pnml, write_pnml
from petriflow.nets.render import render

if TYPE_CHECKING:
    from tests.conftest import MccModel


@pytest.fixture
def node(tmp_path: Path) -> Path:
    b = NetBuilder("node")
    b.place("k/enabled", tokens=1, role="enabled", element="k")
    b.place("k/busy", role="busy", element="k")
    b.transition("k/ti", role="ti", element="k")
    b.arc("k/enabled", "k/ti")
    b.arc("k/ti", "k/busy")
    path = tmp_path / "node.pnml"
    write_pnml(b.build(), path)
    return path


def test_dot_output_is_the_rendered_source(node: Path, tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "node.dot"
    assert main(["render", str(node), "-o", str(out)]) == 0
    assert capsys.readouterr().out == f"wrote {out}\n"
    source = out.read_text(encoding="utf-8")
    assert source == render(read_pnml(node)).source
    assert "cluster_k" in source and "#c0392b" in source


def test_enabled_transitions_on_request(node: Path, tmp_path: Path) -> None:
    out = tmp_path / "node.gv"
    assert main(["render", str(node), "--enabled", "-o", str(out)]) == 0
    assert 'class="transition enabled"' in out.read_text(encoding="utf-8")


@pytest.mark.usefixtures("requires_dot")
def test_svg_of_an_mcc_net(mcc_models: dict[str, MccModel], tmp_path: Path) -> None:
    out = tmp_path / "erk.svg"
    assert main(["render", str(mcc_models["ERK-PT-000001"].path), "--output", str(out)]) == 0
    svg = out.read_text(encoding="utf-8")
    assert "<svg" in svg and "Raf1Star" in svg and "RKIPP_RP" in svg


@pytest.mark.parametrize(
    ("out", "path", "message"),
    [
        ("net.jpeg", None, "unknown suffix '.jpeg'"),
        ("net.dot", "net.txt", "unknown suffix '.txt'"),
    ],
    ids=["output suffix", "input suffix"],
)
def test_bad_input_is_one_line_and_exit_2(node: Path, tmp_path: Path, out: str,
                                          path: str | None, message: str,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    source = str(tmp_path / path) if path else str(node)
    assert main(["render", source, "-o", str(tmp_path / out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("petriflow render: error: ") and message in err
    assert err.count("\n") == 1


def test_without_dot_a_drawing_is_refused_in_one_line(node: Path, tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    assert main(["render", str(node), "-o", str(tmp_path / "node.svg")]) == 2
    err = capsys.readouterr().err
    assert "needs Graphviz's 'dot' program" in err and err.count("\n") == 1


def test_the_output_is_required(node: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["render", str(node)]) == 2
    assert "-o/--output" in capsys.readouterr().err


