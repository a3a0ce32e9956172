"""Where the commands write (petriflow/cli/_output.py): the output given, nothing else."""

from __future__ import annotations

from pathlib import Path

import pytest

from petriflow.cli._output import output_paths
from petriflow.errors import ExportError


def test_several_nets_get_one_file_each() -> None:
    assert output_paths(Path("d/out.svg"), ["only"]) == [Path("d/out.svg")]
    assert output_paths("d/out.svg", ["a/b", "c[⊥]"]) == [Path("d/out-a_b.svg"),
                                                          Path("d/out-c_.svg")]
    # a name cannot climb out of the output's folder
    assert output_paths("d/out.svg", ["..", "x/../y"]) == [Path("d/out-_.svg"),
                                                           Path("d/out-x_.._y.svg")]
    with pytest.raises(ExportError, match="would share output files"):
        output_paths(Path("out.svg"), ["a/b", "a_b"])


@pytest.mark.parametrize("out", ["/", ".", "..", "d/", ""])
def test_a_folder_is_no_output(out: str) -> None:
    with pytest.raises(ExportError, match="names a folder, not a file"):
        output_paths(out, ["a", "b"])
    with pytest.raises(ExportError, match="names a folder, not a file"):
        output_paths(out, ["a"])
