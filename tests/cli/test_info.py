"""Tests of ``petriflow info`` (petriflow/cli/_info.py), through ``petriflow.cli.main``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from petriflow.cli import main
from petriflow.nets import Net
from petriflow.nets.pnml import write_pnml

if TYPE_CHECKING:
    from tests.conftest import MccModel


@pytest.fixture
def small(tmp_path: Path) -> Path:
    net = Net.from_arcs(
        pre={"t": {"p": 2}, "u": ["q"]},
        post={"t": ["q"]},
        read={"u": ["r"]},
        initial={"p": 3, "r": 1},
        name="small",
    )
    path = tmp_path / "small.pnml"
    write_pnml(net, path)
    return path


def test_human_output(small: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", str(small)]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert out.splitlines() == [
        "net 'small'",
        "  places       3",
        "  transitions  2",
        "  arcs         4 (consume 2, produce 1, read 1; largest weight 2)",
        "  initial      4 tokens on 2 places",
        "  is           -",
        "  is not       ordinary, pure, state machine, marked graph, free choice, "
        "extended free choice",
    ]


def test_json_output(small: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", "--json", str(small)]) == 0
    (line,) = capsys.readouterr().out.splitlines()
    facts = json.loads(line)
    assert facts["name"] == "small" and facts["file"] == str(small)
    assert (facts["places"], facts["transitions"], facts["arcs"]) == (3, 2, 4)
    assert (facts["read_arcs"], facts["initial_tokens"], facts["ordinary"]) == (1, 4, False)


def test_every_mcc_net_has_the_published_size(mcc_models: dict[str, MccModel],
                                              capsys: pytest.CaptureFixture[str]) -> None:
    for model in mcc_models.values():
        assert main(["info", "--json", str(model.path)]) == 0
        facts = json.loads(capsys.readouterr().out)
        assert (facts["places"], facts["transitions"]) == (model.places, model.transitions)
        assert facts["read_arcs"] == 0


def test_kanban_counts_its_large_initial_marking(mcc_models: dict[str, MccModel],
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", str(mcc_models["Kanban-PT-02000"].path)]) == 0
    out = capsys.readouterr().out
    assert "initial      8000 tokens on 4 places" in out
    assert "is           ordinary, pure, free choice, extended free choice" in out


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("net.txt", "", "unknown suffix '.txt'; petriflow reads .pnml, .py files"),
        ("missing.pnml", None, "no such file"),
        ("broken.pnml", "<pnml><net", "broken.pnml"),
    ],
    ids=["suffix", "missing", "malformed"],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                          name: str, text: str | None, message: str) -> None:
    path = tmp_path / name
    if text is not None:
        path.write_text(text)
    assert main(["info", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.startswith("petriflow info: error: ") and message in err
    assert err.count("\n") == 1
