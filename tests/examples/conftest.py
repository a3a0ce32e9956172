"""The ``slow`` marker for the examples: proofs that explore many states run only when
selected (``python -m pytest -m slow tests/examples``); otherwise they skip, saying so."""

from __future__ import annotations

import pytest


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "slow: explores many states; select with -m slow")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if "slow" in (config.getoption("markexpr") or ""):
        return
    skip = pytest.mark.skip(reason="slow (the PATSY mission: 555,290 markings, minutes); "
                            "run with: pytest -m slow tests/examples")
    for item in items:
        if "slow" in item.keywords and "examples" in str(item.path):
            item.add_marker(skip)
