"""The ``slow`` marker: tests that explore millions of states run only when selected.

``python -m pytest -m slow tests/check`` runs them; otherwise they are skipped, saying so.
"""

from __future__ import annotations

import pytest


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "slow: explores millions of states; select with -m slow")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if "slow" in (config.getoption("markexpr") or ""):
        return
    skip = pytest.mark.skip(reason="slow (millions of states); run with: pytest -m slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
