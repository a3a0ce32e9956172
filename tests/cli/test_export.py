"""``petriflow export``: PNML and Promela out of a file, to files or standard output."""

from __future__ import annotations

from pathlib import Path

import pytest

from petriflow.cli import EXIT_BAD_INPUT, main
from petriflow.nets import Net
from petriflow.nets.pnml import read_pnml, to_pnml
from petriflow.nets.promela import to_promela

NET = Net.from_arcs(pre={"k/ti": ["c/buf[⊥]"]}, read={"k/ti": ["key"]},
                    post={"k/ti": {"out": 2}}, initial={"c/buf[⊥]": 1, "key": 1}, name="demo")


@pytest.fixture
def source(tmp_path: Path) -> Path:
    path = tmp_path / "demo.pnml"
    path.write_text(to_pnml(NET), encoding="utf-8")
    return path


def test_pnml_to_a_file_reads_back_as_the_same_net(source: Path, tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "copy.pnml"
    assert main(["export", str(source), "--pnml", "-o", str(out)]) == 0
    assert read_pnml(out) == NET
    assert capsys.readouterr().out == f"wrote {out}\n"


def test_promela_to_standard_output(source: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["export", str(source), "--promela", "-o", "-"]) == 0
    assert capsys.readouterr().out == to_promela(NET)


def test_max_tokens_picks_the_promela_type(source: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["export", str(source), "--promela", "--max-tokens", "1000", "-o", "-"]) == 0
    assert capsys.readouterr().out == to_promela(NET, max_tokens=1000)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--promela", "--max-tokens", "-1"], "argument --max-tokens: '-1' is not a count"),
        (["--pnml"], None),
    ],
    ids=["negative max tokens", "unreadable input"],
)
def test_bad_input_is_one_line_and_exit_2(
    argv: list[str], message: str | None, tmp_path: Path, source: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    target = source
    if message is None:
        target = tmp_path / "broken.pnml"
        target.write_text("<pnml><net id='n' type='x'/></pnml>\n")
        message = f"{target}:1: net 'n' has type 'x'; petriflow reads P/T nets"
    assert main(["export", str(target), *argv, "-o", "-"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith("petriflow export: error: ") and message in err
    assert err.count("\n") == 1


def test_unknown_suffixes_are_refused_by_the_shared_loader(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["export", str(tmp_path / "net.txt"), "--pnml", "-o", "-"]) == EXIT_BAD_INPUT
    assert "unknown suffix '.txt'" in capsys.readouterr().err


@pytest.mark.parametrize("formats", [[], ["--pnml", "--promela"]], ids=["none", "both"])
def test_exactly_one_format_is_required(formats: list[str], source: Path) -> None:
    assert main(["export", str(source), *formats, "-o", "-"]) == 2


def test_several_nets_go_to_one_file_each_and_not_to_stdout(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    other = Net.from_arcs(pre={"t": ["p"]}, name="a/b")
    monkeypatch.setattr("petriflow.cli._export.load_nets",
                        lambda path: [("demo", NET), ("a/b", other)])
    out = tmp_path / "all.pnml"
    assert main(["export", "ignored.py", "--pnml", "-o", str(out)]) == 0
    assert read_pnml(tmp_path / "all-demo.pnml") == NET
    assert read_pnml(tmp_path / "all-a_b.pnml") == other
    assert main(["export", "ignored.py", "--pnml", "-o", "-"]) == EXIT_BAD_INPUT
    assert "holds 2 nets ('demo', 'a/b')" in capsys.readouterr().err


def test_nets_whose_file_names_would_clash_are_refused(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr("petriflow.cli._export.load_nets",
                        lambda path: [("a/b", NET), ("a_b", NET)])
    assert main(["export", "x.py", "--promela", "-o", str(tmp_path / "m.pml")]) == EXIT_BAD_INPUT
    assert "would share output files" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
