"""Fixtures shared by the whole test suite.

The Model Checking Contest nets the tests need are vendored in ``benchmarks/mcc`` (public
models, with their published answers in ``known.csv``), so a fresh clone runs every test.
Tests that need Graphviz's ``dot`` program ask for ``requires_dot``.
"""

from __future__ import annotations

import csv
import os
import shutil
from pathlib import Path
from typing import NamedTuple

import pytest
from hypothesis import settings

# Under CI (``CI`` set, as .ci/run does) the property tests draw the same examples on every
# run, so that a red build always means a change broke something; elsewhere they explore
# new examples on every run, which is how the random search finds bugs.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

#: The repository root (the folder holding ``pyproject.toml``).
REPO_ROOT = Path(__file__).resolve().parents[1]
#: Why a test that needs Graphviz's ``dot`` or spin skips, and how to get the tool.
NO_DOT = ("Graphviz's 'dot' program is not installed (Debian/Ubuntu: apt-get install graphviz; "
          ".ci/run installs it)")
NO_SPIN = ("spin and a C compiler (cc) are not installed (Debian/Ubuntu: apt-get install spin "
           "gcc; .ci/run installs them)")

#: The vendored Model Checking Contest nets and their published answers.
MCC_DIR = REPO_ROOT / "benchmarks" / "mcc"


class MccModel(NamedTuple):
    """One row of ``benchmarks/mcc/known.csv``: a contest net and its published answers."""

    name: str
    path: Path
    places: int
    transitions: int
    states: int
    state_edges: int
    max_tokens_in_place: int
    deadlock: bool


@pytest.fixture(scope="session")
def mcc_dir() -> Path:
    """The folder of vendored Model Checking Contest nets (``benchmarks/mcc``)."""
    if not (MCC_DIR / "known.csv").is_file():
        raise AssertionError(f"the vendored MCC nets are missing from {MCC_DIR}")
    return MCC_DIR


@pytest.fixture(scope="session")
def mcc_models(mcc_dir: Path) -> dict[str, MccModel]:
    """The rows of ``known.csv`` by model name, with the path of each PNML file."""
    models = {}
    with (mcc_dir / "known.csv").open(newline="") as handle:
        for row in csv.DictReader(handle):
            name = row["model"]
            models[name] = MccModel(
                name=name,
                path=mcc_dir / f"{name}.pnml",
                places=int(row["places"]),
                transitions=int(row["transitions"]),
                states=int(row["states"]),
                state_edges=int(row["state_edges"]),
                max_tokens_in_place=int(row["max_tokens_in_place"]),
                deadlock=row["deadlock"].strip().upper() == "TRUE",
            )
    return models


@pytest.fixture(scope="session")
def requires_dot() -> str:
    """The path of Graphviz's ``dot``; skips the test when it is not installed."""
    dot = shutil.which("dot")
    if dot is None:
        pytest.skip(NO_DOT)
    return dot


# -- the ``slow`` tier: proofs and explorations of millions of states -------------------------
# ``python -m pytest`` skips them, saying so; ``python -m pytest -m slow tests/check
# tests/examples tests/deploy`` (what .ci/run does after the quick suite) runs them.


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "slow: explores millions of states, or runs a whole "
                            "mission in real time; select with -m slow")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if "slow" in (config.getoption("markexpr") or ""):
        return
    skip = pytest.mark.skip(reason="slow (millions of states, or a mission in real time; "
                            "minutes); run with: pytest -m slow tests/check tests/examples "
                            "tests/deploy")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
