"""The runtime's speed: firings per second, overhead over direct calls, threaded speed-up.

Run with ``python benchmarks/bench_runtime.py`` (about half a minute).  Prints:

1. firings per second of the sequential scheduler on a chain of trivial nodes (target:
   at least 100,000/s);
2. the runtime's overhead over calling the same node functions directly, in the same order,
   on a pipeline whose nodes each do about 1 ms of numpy work (target: under 5 %);
3. the speed-up of the threaded scheduler over the sequential one on a graph of parallel
   branches whose numpy work releases the GIL (bounded by the free cores).

Every ratio compares two figures measured in this same run.
"""

from __future__ import annotations

import os
import time

import numpy as np

from petriflow.graph import Graph, node
from petriflow.runtime import Runtime


@node
def tick() -> int:
    return 1


@node
def same(x: int) -> int:
    return x


@node
def drop(x: int) -> None:
    return None


def trivial_chain(length: int = 8) -> Graph:
    g = Graph("trivial")
    prev = g.add(tick, "src").out
    for i in range(length):
        h = g.add(same, f"n{i}")
        g.connect(prev, h.x)
        prev = h.out
    g.connect(prev, g.add(drop, "sink").x)
    return g


def firings_per_second(steps: int = 400_000) -> float:
    rt = Runtime(trivial_chain(), record=False)
    rt.run(steps=10_000)
    began = time.perf_counter()
    rt.run(steps=steps)
    return steps / (time.perf_counter() - began)


SIZE = 36_000


def _work(a: np.ndarray) -> np.ndarray:
    # element-wise numpy work that releases the GIL; main() sizes it to about 1 ms
    return np.sqrt(np.abs(np.sin(a) * 1.0001 + 0.5))


@node
def camera() -> np.ndarray:
    return _work(np.linspace(0.0, 1.0, SIZE))


@node
def stage(x: np.ndarray) -> np.ndarray:
    return _work(x)


@node
def store(x: np.ndarray) -> None:
    float(x[0])


def pipeline(stages: int = 4) -> Graph:
    g = Graph("pipeline")
    prev = g.add(camera, "camera").out
    for i in range(stages):
        h = g.add(stage, f"stage{i}")
        g.connect(prev, h.x)
        prev = h.out
    g.connect(prev, g.add(store, "store").x)
    return g


def overhead(iterations: int = 150, rounds: int = 3, stages: int = 4,
             ) -> tuple[float, float, float]:
    """Seconds per pipeline iteration, direct and under the runtime, and the overhead."""
    def direct() -> float:
        began = time.perf_counter()
        for _ in range(iterations):
            x = camera.function()
            for _ in range(stages):
                x = stage.function(x)
            store.function(x)
        return (time.perf_counter() - began) / iterations

    rt = Runtime(pipeline(stages), record=False)
    rt.run(steps=2_000)
    per_iteration = 2_000 / rt.profile()["store"].count
    direct()
    # alternate the two, so that a noisy neighbour on the machine hurts both alike
    plain, runtime = [], []
    for _ in range(rounds):
        plain.append(direct())
        done = rt.profile()["store"].count
        began = time.perf_counter()
        rt.run(steps=round(per_iteration * iterations))
        runtime.append((time.perf_counter() - began) / (rt.profile()["store"].count - done))
    best_plain, best_runtime = min(plain), min(runtime)
    return best_plain, best_runtime, best_runtime / best_plain - 1.0


def branches(width: int) -> Graph:
    g = Graph("parallel")
    src = g.add(tick, "src")
    for i in range(width):
        b = g.add(heavy, f"branch{i}")
        g.connect(src.out, b.x)
        g.connect(b.out, g.add(drop, f"sink{i}").x)
    return g


BIG = np.linspace(0.0, 1.0, 200_000)


@node
def heavy(x: int) -> int:
    _work(BIG)
    return x


def speed_up(width: int = 4, iterations: int = 20, rounds: int = 3,
             ) -> tuple[float, float, float]:
    """Best seconds for ``iterations`` of the parallel graph, sequential and threaded."""
    best = {"sequential": float("inf"), "threaded": float("inf")}
    runtimes = {s: Runtime(branches(width), scheduler=s, record=False)  # type: ignore[arg-type]
                for s in best}
    for rt in runtimes.values():
        rt.run(steps=200)
    for _ in range(rounds):  # alternating, as above
        for scheduler, rt in runtimes.items():
            start = rt.profile()["sink0"].count
            began = time.perf_counter()
            while rt.profile()["sink0"].count < start + iterations:
                rt.run(steps=50)
            best[scheduler] = min(best[scheduler], time.perf_counter() - began)
    for rt in runtimes.values():
        rt.close()
    return best["sequential"], best["threaded"], best["sequential"] / best["threaded"]


def _calibrate(target: float = 1e-3) -> int:
    """The array size whose ``_work`` takes about ``target`` seconds here and now."""
    a = np.linspace(0.0, 1.0, SIZE)
    began = time.perf_counter()
    for _ in range(50):
        _work(a)
    took = (time.perf_counter() - began) / 50
    return max(1_000, round(SIZE * target / took))


def main() -> None:
    global SIZE
    SIZE = _calibrate()
    rate = firings_per_second()
    print(f"sequential firings per second, trivial nodes: {rate:,.0f}/s "
          f"(target >= 100,000/s: {'met' if rate >= 100_000 else 'MISSED'})")
    plain, runtime, extra = overhead()
    print(f"pipeline of 6 numpy nodes ({plain / 6 * 1e3:.2f} ms each), best of 3 x 150 "
          f"iterations: direct {plain * 1e3:.3f} ms, runtime {runtime * 1e3:.3f} ms per "
          f"iteration, overhead {extra:+.2%} "
          f"(target < 5%: {'met' if extra < 0.05 else 'MISSED'})")
    seq, thr, ratio = speed_up()
    print(f"4 parallel GIL-releasing branches, best of 3 x 20 iterations: sequential {seq:.3f} s, "
          f"threaded {thr:.3f} s, speed-up x{ratio:.2f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
