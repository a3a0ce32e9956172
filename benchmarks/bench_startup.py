"""Whole-process time of a deadlock check on small MCC nets, against SNAKES and pm4py.

Each tool answers "is a dead marking reachable?" for one ``.pnml`` file in a fresh
process, timed from outside (start-up, imports, parsing, the answer):

- petriflow: ``python -m petriflow check FILE --property deadlock`` (its default methods:
  structural proofs first), and the same with ``--no-structural --no-por`` (the full
  breadth-first search, the work the other two do);
- pm4py (if installed): read the PNML, ``construct_reachability_graph``, count the states
  without successors;
- SNAKES (if installed): ``snakes.pnml.loads``, ``StateGraph.build``, the same count;
- the floors: ``python -c pass`` and ``python -c "import numpy, z3"``.

Rounds are interleaved (every tool once per round); best and median wall seconds are
printed, and each ratio is theirs/ours of the medians with the range of per-round ratios.
A second table gives full-exploration states/s measured inside each process (exploration
only, after parsing) on the nets with the most states.  pm4py and SNAKES are optional:
a tool that is not installed is skipped with a note (``pip install pm4py snakes``).

Python runs with bytecode caches (``PYTHONPYCACHEPREFIX`` in a temporary directory, after
one warm-up run), as an installed package would, whatever ``PYTHONDONTWRITEBYTECODE``
says: without them petriflow, run from its source tree, would recompile every module on
every start while the installed tools would not.

    python benchmarks/bench_startup.py             # 5 rounds
    python benchmarks/bench_startup.py --repeat 3
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
MCC = HERE / "mcc"
SMALL = ["Sudoku-PT-AN01", "ERK-PT-000001", "ShieldRVt-PT-001A", "Angiogenesis-PT-01"]
RATE_NETS = ["Angiogenesis-PT-01", "Raft-PT-02"]

PM4PY = """
import json, sys, time
from pm4py.objects.petri_net.importer import importer
from pm4py.objects.petri_net.utils import reachability_graph
net, im, _ = importer.apply(sys.argv[1])
t = time.perf_counter()
g = reachability_graph.construct_reachability_graph(net, im)
seconds = time.perf_counter() - t
dead = sum(1 for s in g.states if not s.outgoing)
print(json.dumps({"states": len(g.states), "dead": dead, "seconds": seconds}))
"""

SNAKES = """
import json, sys, time
import snakes.pnml
from snakes.nets import StateGraph
net = snakes.pnml.loads(open(sys.argv[1]).read())
net = net[0] if isinstance(net, list) else net
t = time.perf_counter()
g = StateGraph(net)
g.build()
seconds = time.perf_counter() - t
dead = sum(1 for s in g if not list(g.successors(s)))
print(json.dumps({"states": len(g), "dead": dead, "seconds": seconds}))
"""

PETRIFLOW = """
import json, sys, time
from petriflow.check import explore
from petriflow.nets.pnml import read_pnml
net = read_pnml(sys.argv[1])
space = explore(net, progress=False)
print(json.dumps({"states": space.states, "dead": space.deadlocks, "seconds": space.seconds}))
"""


def environment(cache: str) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = cache
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    return env


def tools() -> dict[str, list[str] | None]:
    """Per tool, the command to run on a file (appended), or ``None`` if not installed."""
    py = sys.executable
    return {
        # The floors: the interpreter alone, and the two libraries a check cannot do without.
        "python": [py, "-c", "pass"],
        "numpy+z3": [py, "-c", "import numpy, z3"],
        "petriflow": [py, "-m", "petriflow", "check", "--property", "deadlock"],
        "petriflow-full": [py, "-m", "petriflow", "check", "--property", "deadlock",
                           "--no-structural", "--no-por"],
        "pm4py": [py, "-c", PM4PY] if importlib.util.find_spec("pm4py") else None,
        "snakes": [py, "-c", SNAKES] if importlib.util.find_spec("snakes") else None,
    }


def wall(command: list[str], file: Path, env: dict[str, str]) -> float:
    start = time.perf_counter()
    done = subprocess.run([*command, str(file)], capture_output=True, text=True, env=env,
                          cwd=ROOT, check=False, timeout=600)
    seconds = time.perf_counter() - start
    if done.returncode not in (0, 1):
        raise RuntimeError(f"{command[:4]} on {file.name} failed: {done.stderr[-800:]}")
    return seconds


def spread(ours: list[float], theirs: list[float]) -> str:
    per_round = [b / a for a, b in zip(ours, theirs, strict=True)]
    return (f"{statistics.median(theirs) / statistics.median(ours):5.2f}x "
            f"({min(per_round):.2f}-{max(per_round):.2f})")


def whole_process(repeat: int, env: dict[str, str]) -> None:
    commands = tools()
    for name, command in commands.items():
        if command is None:
            print(f"{name}: not installed, skipped (pip install {name})")
    present = {k: v for k, v in commands.items() if v is not None}
    print(f"\nwhole-process seconds, best / median of {repeat}; ratios: theirs / petriflow's "
          f"(default check, and full search) with the range over rounds")
    for net in SMALL:
        file = MCC / f"{net}.pnml"
        for command in present.values():
            wall(command, file, env)  # warm-up: bytecode caches, page cache
        times: dict[str, list[float]] = {k: [] for k in present}
        for _ in range(repeat):
            for name, command in present.items():
                times[name].append(wall(command, file, env))
        cells = [f"{k} {min(v):.3f}/{statistics.median(v):.3f}" for k, v in times.items()]
        ratios = [f"{k}/{ours} {spread(times[ours], v)}"
                  for k, v in times.items() if k in ("pm4py", "snakes")
                  for ours in ("petriflow", "petriflow-full")]
        print(f"{net:20} " + "  ".join(cells))
        if ratios:
            print(f"{'':20} " + "  ".join(ratios))


def rates(repeat: int, env: dict[str, str]) -> None:
    children = {"petriflow": PETRIFLOW}
    if importlib.util.find_spec("pm4py"):
        children["pm4py"] = PM4PY
    if importlib.util.find_spec("snakes"):
        children["snakes"] = SNAKES
    print(f"\nfull exploration inside the process, states/s, best / median of {repeat}; "
          f"ratios: petriflow / theirs (range over rounds)")
    for net in RATE_NETS:
        file = MCC / f"{net}.pnml"
        got: dict[str, list[float]] = {k: [] for k in children}
        states: dict[str, int] = {}
        for _ in range(repeat):
            for name, code in children.items():
                done = subprocess.run([sys.executable, "-c", code, str(file)],
                                      capture_output=True, text=True, env=env, cwd=ROOT,
                                      check=True, timeout=1200)
                record = json.loads(done.stdout.strip().splitlines()[-1])
                states[name] = record["states"]
                got[name].append(record["states"] / max(record["seconds"], 1e-6))
        if len(set(states.values())) != 1:
            raise RuntimeError(f"the tools disagree on the states of {net}: {states}")
        cells = [f"{k} {max(v):,.0f}/{statistics.median(v):,.0f}" for k, v in got.items()]
        ours = got["petriflow"]
        ratios = [f"petriflow/{k} {spread(v, ours)}" for k, v in got.items() if k != "petriflow"]
        print(f"{net:20} {states['petriflow']:>7,} states  " + "  ".join(cells))
        if ratios:
            print(f"{'':20} " + "  ".join(ratios))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--no-rates", action="store_true", help="skip the states/s table")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-startup-pycache-") as cache:
        env = environment(cache)
        whole_process(args.repeat, env)
        if not args.no_rates:
            rates(min(args.repeat, 3), env)


if __name__ == "__main__":
    main()
