"""Start-up: a command imports what it needs, when it needs it (petriflow/cli/__init__.py).

scipy, networkx and z3 take a large share of a second to import; ``petriflow --version``
must load none of them, and ``petriflow check`` on a ``.pnml`` file neither scipy,
networkx, graphviz nor the graph compiler and the runtime (nor z3, where a search decides
before a structural proof is tried).  Each case runs in a fresh
interpreter, whose ``sys.modules`` says what was imported.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from petriflow.nets import Net
from petriflow.nets.pnml import write_pnml
from tests.conftest import REPO_ROOT

_PROBE = """
import contextlib, io, json, sys
from petriflow.cli import main
out = io.StringIO()
try:
    with contextlib.redirect_stdout(out):
        code = main(sys.argv[1:])
except SystemExit as stop:
    code = stop.code
print(json.dumps({"code": code, "out": out.getvalue(), "modules": sorted(sys.modules)}))
"""

HEAVY = ("scipy", "networkx", "z3", "graphviz")


def imported(*argv: str) -> tuple[int, str, set[str]]:
    done = subprocess.run([sys.executable, "-c", _PROBE, *argv], capture_output=True,
                          text=True, cwd=REPO_ROOT, timeout=120, check=True)
    record = json.loads(done.stdout.splitlines()[-1])
    return record["code"], record["out"], set(record["modules"])


def tops(modules: set[str]) -> set[str]:
    return {m.split(".")[0] for m in modules}


def test_version_imports_no_heavy_library() -> None:
    code, out, modules = imported("--version")
    assert code == 0 and out.startswith("petriflow ")
    assert not tops(modules) & {*HEAVY, "numpy"}
    # the command's own parser (one-line refusals, argument types) and the error tree only
    assert not {m for m in modules if m.startswith("petriflow.")} - {
        "petriflow.cli", "petriflow.cli._args", "petriflow.errors"}


def test_checking_a_pnml_file_loads_neither_scipy_nor_the_compiler(tmp_path: Path) -> None:
    path = tmp_path / "toggle.pnml"
    write_pnml(Net.from_arcs(pre={"on": ["off"]}, post={"on": ["lit"]}, initial={"off": 1},
                             name="toggle"), path)
    code, out, modules = imported("check", str(path), "--property", "deadlock,safe")
    assert code == 1 and "toggle: deadlock   violated" in out
    assert not tops(modules) & {"scipy", "networkx", "graphviz", "z3"}  # the probes decide
    assert not modules & {"petriflow.compile", "petriflow.graph", "petriflow.runtime",
                          "petriflow.equiv", "petriflow.nodes", "petriflow.sim",
                          "petriflow.check.equivalence", "petriflow.check.lts"}


def test_a_proof_loads_z3_when_it_runs(tmp_path: Path) -> None:
    # Kanban-style: few places, a space far too large for the probes; the proof answers.
    n = 100_000
    net = Net.from_arcs(pre={"make": ["free"], "use": ["made"]},
                        post={"make": ["made"], "use": ["free"]},
                        initial={"free": n}, name="pool")
    path = tmp_path / "pool.pnml"
    write_pnml(net, path)
    code, out, modules = imported("check", str(path), "--property", "deadlock")
    assert code == 0 and "pool: deadlock   holds  (structural: " in out
    assert "z3" in tops(modules)


def test_the_top_level_names_still_import_on_first_use() -> None:
    import petriflow
    import petriflow.check

    assert petriflow.Graph.__module__.startswith("petriflow.graph")
    assert callable(petriflow.compile_graph) and "Runtime" in dir(petriflow)
    assert petriflow.check.LTS.__module__ == "petriflow.check.lts"
    assert petriflow.check.prove_safe.__module__ == "petriflow.check.structural"
    assert all(hasattr(petriflow.check, name) for name in petriflow.check.__all__)
