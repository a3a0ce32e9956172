"""The README's Python examples run as written, in the order a reader meets them."""

from __future__ import annotations

import re
import sys
import types
from typing import Any

import pytest

from tests.conftest import REPO_ROOT

README = (REPO_ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"^```python\n(.*?)^```$", README, flags=re.S | re.M)


def test_the_readme_has_its_examples() -> None:
    # the graph, the first node's run, the library call and the tests for CI
    assert len(BLOCKS) >= 4
    assert "class Pose" in BLOCKS[0] and "Path = " in BLOCKS[0]  # defined where used


def test_the_readme_code_runs_as_written(capsys: pytest.CaptureFixture[str],
                                        monkeypatch: pytest.MonkeyPatch) -> None:
    # one module, as a reader's script would be (dataclasses and type hints look it up)
    module = types.ModuleType("readme_example")
    monkeypatch.setitem(sys.modules, module.__name__, module)
    namespace: dict[str, Any] = module.__dict__
    for block in BLOCKS:
        # dont_inherit: the blocks run without this file's ``from __future__`` imports
        exec(compile(block, "README.md", "exec", dont_inherit=True), namespace)
    out = capsys.readouterr().out.split("\n")
    assert out[:3] == ["8", "16", "param-type"]  # the tap before and after set_param
    assert any(line.startswith("Verdict.HOLDS") for line in out)
    tests = {name: f for name, f in namespace.items() if name.startswith("test_")}
    assert len(tests) == 3
    for test in tests.values():
        test()
