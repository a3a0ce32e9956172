"""Full-exploration speed of petriflow's explorer against spin, on the same nets, in one run.

For each net: petriflow's :func:`~petriflow.check.explore` (states per second over the whole
reachable state space) and spin 6's ``pan`` on the Promela model
:func:`petriflow.nets.promela.write_promela` writes for the same net (compiled with ``-O2
-DSAFETY -DNOREDUCE``, run with ``-n -c0``); the ratio is ours / spin's states per second.
spin's time is the ``elapsed time`` pan reports (generating and compiling the model is not
timed; the wall time of the pan process is printed beside it).  The Referendum run also
reports peak memory: the explorer's own figure (``peak_bytes``: what the resident size grew
by during the search, or its arrays where those say more)
and the maximum resident set size of a child process that does only that exploration
(``getrusage``).

    python benchmarks/bench_explore.py            # everything (about ten minutes)
    python benchmarks/bench_explore.py --quick    # skip Referendum-PT-0015
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from philosophers import philosophers  # noqa: E402

from petriflow.check import explore  # noqa: E402
from petriflow.nets import Net  # noqa: E402
from petriflow.nets.pnml import read_pnml  # noqa: E402
from petriflow.nets.promela import write_promela  # noqa: E402

MCC = HERE / "mcc"
REFERENDUM = "Referendum-PT-0015"

_CHILD = """
import json, resource, sys
from petriflow.check import explore
from petriflow.nets.pnml import read_pnml
s = explore(read_pnml(sys.argv[1]), progress=False)
print(json.dumps({"states": s.states, "edges": s.edges, "seconds": s.seconds,
                  "peak_bytes": s.peak_bytes,
                  "maxrss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}))
"""


def spin_rate(net: Net, hash_bits: int) -> tuple[int, float, float] | None:
    """spin's (states, pan's elapsed seconds, wall seconds) for a full search of ``net``;
    ``None`` without spin.

    The pipeline is :func:`~petriflow.nets.promela.run_spin`'s (its Promela model, ``spin
    -a``, ``cc -O2 -DSAFETY -DNOREDUCE``, ``pan -n -c0``), run here step by step so that pan
    runs once, timed, and its report is read with counts in exponent notation too (pan
    writes ``1.4348907e+08 transitions`` on Referendum, which ``run_spin`` cannot parse).
    """
    if shutil.which("spin") is None or shutil.which("cc") is None:
        return None
    with tempfile.TemporaryDirectory(prefix="bench-spin-") as tmp:
        write_promela(net, Path(tmp) / "net.pml")
        subprocess.run(["spin", "-a", "net.pml"], cwd=tmp, check=True, capture_output=True)
        subprocess.run(["cc", "-O2", "-DSAFETY", "-DNOREDUCE", "-o", "pan", "pan.c"], cwd=tmp,
                       check=True, capture_output=True)
        start = time.perf_counter()
        done = subprocess.run(["./pan", "-n", "-c0", "-m10000000", f"-w{hash_bits}"], cwd=tmp,
                              capture_output=True, text=True, check=False)
        wall = time.perf_counter() - start
    stored = re.search(r"([0-9.e+]+) states, stored", done.stdout)
    elapsed = re.search(r"pan: elapsed time ([0-9.e+]+) seconds", done.stdout)
    if stored is None:
        raise RuntimeError(f"pan failed on {net.name}: {done.stdout[-500:]}")
    return int(float(stored.group(1))), float(elapsed.group(1)) if elapsed else wall, wall


def bench(label: str, net: Net, hash_bits: int) -> dict[str, object]:
    space = explore(net, progress=False)
    ours = space.states / space.seconds
    spin = spin_rate(net, hash_bits)
    row: dict[str, object] = {"net": label, "states": space.states, "edges": space.edges,
                              "seconds": round(space.seconds, 3), "states_per_s": round(ours)}
    if spin is None:
        print(f"{label:22} {space.states:>12,} states  ours {ours:>11,.0f}/s  spin: not installed")
        return row
    spin_states, spin_seconds, spin_wall = spin
    theirs = spin_states / max(spin_seconds, 1e-3)
    row.update(spin_states=spin_states, spin_seconds=round(spin_seconds, 3),
               spin_wall_seconds=round(spin_wall, 3),
               spin_states_per_s=round(theirs), ratio=round(ours / theirs, 2))
    same = "" if spin_states == space.states else f"  (spin counted {spin_states:,})"
    print(f"{label:22} {space.states:>12,} states  ours {ours:>11,.0f}/s ({space.seconds:7.2f} s)"
          f"  spin {theirs:>11,.0f}/s ({spin_seconds:7.2f} s, wall {spin_wall:7.2f} s)"
          f"  ratio {ours / theirs:5.2f}{same}")
    return row


def referendum_memory() -> dict[str, int]:
    """Peak memory of a child process exploring Referendum-PT-0015 and nothing else."""
    done = subprocess.run([sys.executable, "-c", _CHILD, str(MCC / f"{REFERENDUM}.pnml")],
                          capture_output=True, text=True, check=True, cwd=HERE.parent)
    data = json.loads(done.stdout.strip().splitlines()[-1])
    return {"peak_bytes": data["peak_bytes"], "maxrss_bytes": data["maxrss"]}


def main(quick: bool) -> None:
    rows = []
    nets: list[tuple[str, Net, int]] = []
    if MCC.is_dir():
        nets.append(("Raft-PT-02", read_pnml(MCC / "Raft-PT-02.pnml"), 20))
        if not quick:
            nets.append((REFERENDUM, read_pnml(MCC / f"{REFERENDUM}.pnml"), 26))
    else:
        print(f"MCC nets not found at {MCC}; only the philosophers run")
    for n in (8, 10, 12) if quick else (8, 10, 12, 13):
        nets.append((f"Philosophers-{n}", philosophers(n), 24))
    for label, net, bits in nets:
        rows.append(bench(label, net, bits))
    if not quick and MCC.is_dir():
        memory = referendum_memory()
        gib = 1 << 30
        print(f"{REFERENDUM} peak memory: the search's {memory['peak_bytes'] / gib:.2f} GiB,"
              f" max RSS of the exploring process {memory['maxrss_bytes'] / gib:.2f} GiB")
        rows.append({"net": REFERENDUM, **memory})
    print(json.dumps(rows))


if __name__ == "__main__":
    main("--quick" in sys.argv[1:])
