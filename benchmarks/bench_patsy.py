"""The whole PATSY mission graph (``examples/patsy_mission.py``) against the clock.

Run ``python benchmarks/bench_patsy.py``.  Two measurements, each against a baseline run in
the same process:

1. **Simulated time** (``SimClock``): the whole mission, run as fast as the machine allows;
   prints simulated seconds per wall second (the real-time factor: above 1 the graph, the
   simulation and the sensors together are faster than real time) and wall milliseconds
   per odometry tick.  The baseline is the same graph's sources alone (odometry, laser and
   camera reading the simulation, nothing processed), so the ratio is the cost of the
   perception and control on top of simulating.
2. **Real time** (``RealClock``, ``--real SECONDS``, default 10): the graph runs at its
   nominal 10 Hz odometry rate on the wall clock; prints the achieved tick rate (Hz) and
   its ratio to the nominal one, and the longest gap between ticks.
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import sys
import time
from pathlib import Path
from types import ModuleType

from petriflow.graph import Graph
from petriflow.robots import run_mission
from petriflow.runtime import RealClock, Runtime, SimClock

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "patsy_mission.py"


def _example() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_patsy_example", EXAMPLE)
    if spec is None or spec.loader is None:
        raise SystemExit(f"cannot import {EXAMPLE}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _sources_only(graph: Graph) -> Graph:
    """The sensor part of ``graph``: odometry, laser and camera readers and nothing else."""
    keep = {"odom", "laser", "camera", "every_third"}
    g = Graph("patsy_sources", level="afg")
    for k in keep:
        inst = graph.nodes[k]
        g.add(inst.type, k, **dict(inst.params))  # type: ignore[arg-type]
    for c in graph.connections:
        if c.src.owner in keep and c.dst.owner in keep:
            g.connect(f"{c.src.owner}.{c.src.port}", f"{c.dst.owner}.{c.dst.port}")
    return g


def simulated(example: ModuleType) -> None:
    graph, link = example.build()
    began = time.perf_counter()
    with Runtime(graph, clock=SimClock(), record=False) as rt:
        finished = run_mission(rt, link, duration=example.MISSION_TIME)
        ticks = rt.profile()["odom"].count
    wall = time.perf_counter() - began
    sim_time = link.sim.time
    base_graph, _ = example.build()
    base = _sources_only(base_graph)
    began = time.perf_counter()
    with Runtime(base, clock=SimClock(), record=False) as rt:
        rt.run(duration=sim_time)
        base_ticks = rt.profile()["odom"].count
    base_wall = time.perf_counter() - began
    print(f"simulated time: mission {'finished' if finished else 'NOT finished'} after "
          f"{sim_time:.1f} s simulated in {wall:.2f} s wall")
    print(f"  whole graph : {sim_time / wall:6.2f} x real time, "
          f"{wall / ticks * 1e3:6.2f} ms per odometry tick ({ticks} ticks)")
    print(f"  sources only: {sim_time / base_wall:6.2f} x real time, "
          f"{base_wall / base_ticks * 1e3:6.2f} ms per tick (baseline)")
    print(f"  cost of perception and control: {wall / base_wall:.2f} x the baseline")


def real(example: ModuleType, seconds: float) -> None:
    graph, _ = example.build()
    clock = RealClock()
    with Runtime(graph, clock=clock, record=False) as rt:
        tap = rt.tap("odom.state->mission.state")
        rt.run(duration=seconds)
    times = [m.time for m in tap.messages]
    gaps = [b - a for a, b in itertools.pairwise(times)]
    rate = (len(times) - 1) / (times[-1] - times[0]) if len(times) > 1 else 0.0
    nominal = float(graph.nodes["odom"].type.rate)  # type: ignore[union-attr]
    print(f"real time ({seconds:.0f} s on the wall clock): {rate:.2f} Hz achieved of "
          f"{nominal:.0f} Hz nominal ({rate / nominal:.2f} x), longest gap "
          f"{max(gaps, default=0.0) * 1e3:.0f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real", type=float, default=10.0, metavar="SECONDS")
    args = parser.parse_args()
    example = _example()
    simulated(example)
    real(example, args.real)


if __name__ == "__main__":
    main()
