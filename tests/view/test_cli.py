"""``petriflow view`` on the command line: the printed URL, Ctrl-C, bad input, and that
the other commands never load the web stack."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import urllib.request

from petriflow.cli import main
from tests.view.conftest import ROOT, require_view

require_view()

FIGURE = str(ROOT / "examples" / "figure_3_17.py")


def _command(*args: str) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    return subprocess.Popen([sys.executable, "-m", "petriflow", "view", *args], cwd=ROOT,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def test_view_prints_its_url_serves_the_page_and_stops_on_ctrl_c():
    process = _command(FIGURE, "--port", "0", "--no-open")
    try:
        line = process.stdout.readline()
        assert "figure_3_17" in line and "http://127.0.0.1:" in line
        url = line.split(" on ", 1)[1].split(" ", 1)[0]
        page = urllib.request.urlopen(url, timeout=10).read().decode()
        assert "petriflow view" in page
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=20)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode in (0, 130), err
    assert "Traceback" not in err


def test_view_refuses_a_file_that_is_no_graph_and_a_port_in_use(capsys):
    assert main(["view", str(ROOT / "README.md"), "--no-open"]) == 2
    assert "is no graph file (.py)" in capsys.readouterr().err
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = str(taken.getsockname()[1])
        assert main(["view", FIGURE, "--no-open", "--port", port]) == 2
    assert f"cannot listen on 127.0.0.1:{port}" in capsys.readouterr().err
    assert main(["view", FIGURE, "--port", "70000"]) == 2


def test_check_does_not_load_the_web_stack():
    code = ("import sys; from petriflow.cli import main; "
            f"main(['check', {FIGURE!r}, '--property', 'deadlock']); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('starlette', 'uvicorn', 'petriflow') and 'view' in m or "
            "m.split('.')[0] in ('starlette', 'uvicorn')))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, env={**os.environ, "PYTHONPATH": str(ROOT)}, check=False)
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stderr
