"""Fixtures of the view's tests: a view server on a free port and a real browser.

The browser is Debian's ``chromium`` driven by Playwright for Python (no browser
download: Playwright's own browsers are never installed); tests that need it skip, saying
how to get it, where it or Playwright is missing.  Every server and browser a test starts
is stopped in its teardown.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

#: Why the view's tests skip without the web stack, and how to get it.
NO_VIEW = ("petriflow view needs the 'view' extra: pip install 'petriflow[view]' (.ci/run "
           "installs it)")


def require_view() -> None:
    """Skip the calling test module where the web stack of the ``view`` extra is missing."""
    pytest.importorskip("starlette", reason=NO_VIEW)
    pytest.importorskip("uvicorn", reason=NO_VIEW)


#: Debian's chromium, which the browser tests drive.
CHROMIUM = "/usr/bin/chromium"
NO_BROWSER = ("the browser tests need Debian's chromium (apt-get install chromium; .ci/run "
              "installs it) and Playwright for Python (pip install playwright; never "
              "'playwright install')")
HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


@pytest.fixture
def serve() -> Iterator[Callable[..., object]]:
    """``serve(path, prune=())``: a started view server of graph file ``path``."""
    from petriflow.view import Session, ViewServer

    started: list[ViewServer] = []

    def start(path: str | Path, prune: tuple[str, ...] = ()) -> ViewServer:
        server = ViewServer(Session(path, prune=prune), port=0)
        server.start()
        started.append(server)
        return server

    yield start
    for server in started:
        server.stop()


@pytest.fixture(scope="session")
def browser() -> Iterator[object]:
    """A headless chromium of a fresh profile (skips where there is none)."""
    if shutil.which(CHROMIUM) is None:
        pytest.skip(NO_BROWSER)
    sync_api = pytest.importorskip("playwright.sync_api", reason=NO_BROWSER)
    profile = tempfile.mkdtemp(prefix="petriflow-view-chromium-")
    args = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync"]
    with sync_api.sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=args,
            viewport={"width": 1280, "height": 860})
        try:
            yield context
        finally:
            context.close()
    shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture
def page(browser: object) -> Iterator[object]:
    """A fresh tab of :func:`browser`, closed after the test."""
    tab = browser.new_page()  # type: ignore[attr-defined]
    tab.set_default_timeout(15_000)
    yield tab
    tab.close()
