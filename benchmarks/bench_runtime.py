"""The runtime's speed against its baselines and peers, measured in interleaved rounds.

Run with ``python benchmarks/bench_runtime.py`` (under a minute; ``--quick``: about 10
seconds; ``--rounds N``: more rounds, at least 5).  Prints:

1. messages per second through a 10-node chain of trivial functions (a source, 8 stages,
   a sink): petriflow's sequential and threaded schedulers (and the sequential one firing
   transition by transition, ``fused=False``), the same functions called
   directly in a Python loop, and, when they are installed, the peers streamz, RxPY
   (``reactivex``) and py_trees, each running a 10-node chain of the same trivial
   functions (a peer that is missing is skipped with a note; none is a dependency);
   targets: sequential at least streamz's messages/s, threaded at least 0.9x sequential,
   at least 100,000 firings/s;
2. the latency of a message through the same chain when its source runs at 100 Hz, as a
   robot's control loop does (median per round and the 99th percentile of all messages),
   against the same functions called one after the other;
3. the runtime's overhead over calling the same node functions directly, in the same order,
   on a pipeline whose nodes each do about 1 ms of numpy work (target: under 3 %);
4. the speed-up of the threaded scheduler over the sequential one on 2 parallel branches
   whose numpy work releases the GIL (target: at least 1.7x; never more than the cores),
   and on 4, beside the same work on bare threads waiting for each other every message
   (the ceiling the machine allows).

**How the figures are made honest.**  Every contender runs once in every round, the order
rotating from round to round, so that a noisy neighbour on the machine hurts all of them
alike; each figure is the best and the median of the rounds with their range.  A ratio is
taken per round (both sides measured side by side) and printed as its median and range.
A target is ``met`` only when the worst round meets it, ``MISSED`` when even the best round
misses it, and ``not supported by the spread`` in between.  A round that is impossible is
noise and makes a figure unsupported: a threaded speed-up above the machine's usable cores,
or the runtime faster than the direct calls it makes by more than the overhead to resolve.

**The allocator is pinned.**  The numpy nodes allocate arrays of a few hundred kilobytes.
glibc's malloc moves its threshold for serving those by ``mmap`` as it goes and trims the
heap's top after frees, so whether a call page-faults depends on the heap's history, not on
the code timed: the direct loop took 736 minor faults an iteration where the runtime, which
holds its messages a little longer, took 290, and a worker thread's own arena took almost
none (the "speed-up" of 2.6x on 2 cores the branches showed came from that).  ``main`` fixes
both thresholds with ``mallopt`` before anything is measured (``--no-pin`` leaves them), and
the sections print the minor faults an iteration of each contender, so that a figure a
fault count explains can be seen as such.
"""

from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import math
import os
import resource
import statistics
import threading
import time
from collections.abc import Callable, Sequence
from importlib.metadata import version
from typing import Any

import numpy as np

from petriflow.graph import Graph, node
from petriflow.runtime import Runtime

#: Nodes in the trivial chain: a source, ``CHAIN - 2`` stages and a sink.
CHAIN = 10


def inc(x: int) -> int:
    return x + 1


def first() -> int:
    return 0


def last(x: int) -> None:
    return None


@node
def tick() -> int:
    return first()


@node
def same(x: int) -> int:
    return inc(x)


@node
def drop(x: int) -> None:
    return last(x)


def chain_of(name: str, source: Any, stage: Any, sink: Any) -> Graph:
    """A chain of ``CHAIN`` nodes: ``source``, ``CHAIN - 2`` times ``stage``, and ``sink``."""
    g = Graph(name)
    prev = g.add(source, "src").out
    for i in range(CHAIN - 2):
        h = g.add(stage, f"n{i}")
        g.connect(prev, h.x)
        prev = h.out
    g.connect(prev, g.add(sink, "sink").x)
    return g


def trivial_chain() -> Graph:
    return chain_of("trivial", tick, same, drop)


# -- contenders of the trivial chain: each makes a callable that pushes ``n`` messages ----

Pusher = Callable[[int], None]


def direct_pusher() -> Pusher:
    """The same functions called in a plain loop: the floor of any runtime."""
    def push(n: int) -> None:
        for _ in range(n):
            x = first()
            for _ in range(CHAIN - 2):
                x = inc(x)
            last(x)
    return push


def streamz_pusher() -> Pusher:
    from streamz import Stream

    source = Stream()
    stream = source
    for _ in range(CHAIN - 2):
        stream = stream.map(inc)
    stream.sink(last)

    def push(n: int) -> None:
        for _ in range(n):
            source.emit(first())
    return push


def rx_pusher() -> Pusher:
    from reactivex import operators
    from reactivex.subject import Subject

    source: Subject[int] = Subject()
    source.pipe(*[operators.map(inc) for _ in range(CHAIN - 2)]).subscribe(on_next=last)

    def push(n: int) -> None:
        for _ in range(n):
            source.on_next(first())
    return push


def py_trees_pusher() -> Pusher:
    import py_trees

    class Call(py_trees.behaviour.Behaviour):  # type: ignore[misc]
        """A behaviour that calls one trivial function on a shared value and succeeds."""

        def __init__(self, name: str, box: list[Any], function: Callable[..., Any],
                     source: bool = False) -> None:
            super().__init__(name)
            self.box, self.function, self.source = box, function, source

        def update(self) -> Any:
            box = self.box
            box[0] = self.function() if self.source else self.function(box[0])
            return py_trees.common.Status.SUCCESS

    box: list[Any] = [0]
    children = [Call("src", box, first, source=True),
                *[Call(f"n{i}", box, inc) for i in range(CHAIN - 2)], Call("sink", box, last)]
    root = py_trees.composites.Sequence("chain", memory=False, children=children)

    def push(n: int) -> None:
        for _ in range(n):
            root.tick_once()
    return push


PEERS: dict[str, tuple[str, Callable[[], Pusher]]] = {
    "streamz": ("streamz", streamz_pusher),
    "RxPY": ("reactivex", rx_pusher),
    "py_trees": ("py_trees", py_trees_pusher),
}


def _installed(module: str) -> bool:
    try:
        __import__(module)
    except ImportError:
        return False
    return True


def _rate_of(push: Pusher, budget: float) -> float:
    """Messages per second of ``push`` over about ``budget`` seconds."""
    batch, done = 200, 0
    began = time.perf_counter()
    while True:
        push(batch)
        done += batch
        took = time.perf_counter() - began
        if took >= budget:
            return done / took
        batch = min(batch * 2, 20_000)


class _PetriflowChain:
    """A runtime of the trivial chain; ``rate`` runs it for a budget, in messages/s."""

    def __init__(self, scheduler: str, fused: bool = True) -> None:
        self.rt = Runtime(trivial_chain(), scheduler=scheduler, record=False,  # type: ignore[arg-type]
                          fused=fused)
        self.rt.run(steps=5_000)  # warm up
        self.firings = 0.0

    def rate(self, budget: float) -> float:
        rt = self.rt
        messages, steps = rt.profile()["sink"].count, rt.steps
        report = rt.run(duration=budget)
        delivered = rt.profile()["sink"].count - messages
        self.firings = (rt.steps - steps) / max(delivered, 1)
        return delivered / report.wall


# -- latency at a robot's rate -------------------------------------------------------

#: the rate of the latency chain's source, Hz (a robot's control loop runs at 30-100 Hz)
RATE = 100.0
#: seconds the latency chain's sink took each message after its source made it
LATENCIES: list[float] = []


@node
def stamp() -> float:
    return time.perf_counter()


@node
def hop(x: float) -> float:
    return x


@node
def arrived(x: float) -> None:
    LATENCIES.append(time.perf_counter() - x)


def latency_chain() -> Graph:
    return chain_of("latency", stamp, hop, arrived)


def _latencies(rt: Runtime, seconds: float) -> list[float]:
    LATENCIES.clear()
    rt.run(duration=seconds)
    return list(LATENCIES)


def _direct_latency(messages: int) -> list[float]:
    """The floor: the same functions called one after the other."""
    out = []
    for _ in range(messages):
        x = time.perf_counter()
        for _ in range(CHAIN - 2):
            x = hop.function(x)
        out.append(time.perf_counter() - x)
    return out


def latency_section(rounds: int, seconds: float) -> None:
    runtimes = {s: Runtime(latency_chain(), scheduler=s, record=False,  # type: ignore[arg-type]
                           rates={"src": RATE}) for s in ("sequential", "threaded")}
    for rt in runtimes.values():
        rt.run(duration=0.1)
    taken: dict[str, list[float]] = {s: [] for s in runtimes}
    taken["direct calls"] = []
    medians = interleave({
        **{s: (lambda s=s, rt=rt: _keep(taken[s], _latencies(rt, seconds)))  # type: ignore[misc]
           for s, rt in runtimes.items()},
        "direct calls": lambda: _keep(taken["direct calls"],
                                      _direct_latency(int(RATE * seconds)))}, rounds)
    for rt in runtimes.values():
        rt.close()
    print(f"latency of a {CHAIN}-node chain whose source runs at {RATE:g} Hz, source to sink, "
          f"{rounds} interleaved rounds of {seconds:g} s, microseconds:")
    for name, values in medians.items():
        all_of = sorted(taken[name])
        p99 = all_of[min(len(all_of) - 1, int(0.99 * len(all_of)))] if all_of else math.nan
        per_round = spread([v * 1e6 for v in values], "{:.0f}", lower=True)
        print(f"  {name.ljust(12)}  median per round {per_round}; p99 of all "
              f"{len(all_of)} messages {p99 * 1e6:.0f}")


def _keep(into: list[float], latencies: list[float]) -> float:
    into.extend(latencies)
    return statistics.median(latencies) if latencies else math.nan


# -- the numpy pipeline ---------------------------------------------------------------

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


STAGES = 4


def pipeline() -> Graph:
    g = Graph("pipeline")
    prev = g.add(camera, "camera").out
    for i in range(STAGES):
        h = g.add(stage, f"stage{i}")
        g.connect(prev, h.x)
        prev = h.out
    g.connect(prev, g.add(store, "store").x)
    return g


def _direct_pipeline(iterations: int) -> float:
    """Seconds per iteration of the pipeline's functions called directly."""
    began = time.perf_counter()
    for _ in range(iterations):
        x = camera.function()
        for _ in range(STAGES):
            x = stage.function(x)
        store.function(x)
    return (time.perf_counter() - began) / iterations


def _runtime_pipeline(rt: Runtime, iterations: int) -> float:
    """Seconds per iteration of the pipeline under ``rt`` (``iterations`` messages)."""
    done = rt.profile()["store"].count
    began = time.perf_counter()
    while rt.profile()["store"].count < done + iterations:
        rt.run(steps=200)
    return (time.perf_counter() - began) / (rt.profile()["store"].count - done)


# -- parallel branches ----------------------------------------------------------------

BIG = np.linspace(0.0, 1.0, 200_000)


@node
def heavy(x: int) -> int:
    _work(BIG)
    return x


@node
def nothing(x: int) -> None:
    return None


def branches(width: int = 4) -> Graph:
    g = Graph("parallel")
    src = g.add(tick, "src")
    for i in range(width):
        b = g.add(heavy, f"branch{i}")
        g.connect(src.out, b.x)
        g.connect(b.out, g.add(nothing, f"sink{i}").x)
    return g


def _delivered(rt: Runtime, sinks: Sequence[str]) -> int:
    """The messages every one of ``sinks`` has taken (the fewest of them)."""
    profile = rt.profile()
    return min(profile[k].count for k in sinks)


def _branch_seconds(rt: Runtime, iterations: int) -> float:
    """Seconds until every branch has delivered ``iterations`` more messages."""
    sinks = [k for k in rt.profile() if k.startswith("sink")]
    start = _delivered(rt, sinks)
    began = time.perf_counter()
    while _delivered(rt, sinks) < start + iterations:
        rt.run(steps=50)
    return time.perf_counter() - began


# -- rounds and verdicts --------------------------------------------------------------

def interleave(contenders: dict[str, Callable[[], float]], rounds: int,
               ) -> dict[str, list[float]]:
    """Run every contender once a round, the order rotating from round to round."""
    names = list(contenders)
    results: dict[str, list[float]] = {n: [] for n in names}
    for r in range(rounds):
        shift = r % len(names)
        for name in names[shift:] + names[:shift]:
            results[name].append(contenders[name]())
    return results


def spread(values: Sequence[float], fmt: str = "{:,.0f}", *, lower: bool = False) -> str:
    """``best B, median M, range [LO, HI]`` of one figure over the rounds (the best is the
    lowest for a time, with ``lower``).

    >>> spread([3.0, 1.0, 2.0]), spread([3.0, 1.0, 2.0], lower=True)
    ('best 3, median 2, range [1, 3]', 'best 1, median 2, range [1, 3]')
    """
    best = min(values) if lower else max(values)
    return (f"best {fmt.format(best)}, median {fmt.format(statistics.median(values))}, "
            f"range [{fmt.format(min(values))}, {fmt.format(max(values))}]")


def ratio_text(ratios: Sequence[float]) -> str:
    return (f"x{statistics.median(ratios):.2f} (range x{min(ratios):.2f}-x{max(ratios):.2f} "
            f"over {len(ratios)} rounds)")


def verdict(values: Sequence[float], meets: Callable[[float], bool]) -> str:
    """``met`` when every round meets the target, ``MISSED`` when none does, and ``not
    supported by the spread`` when some do and some do not.

    >>> verdict([1.2, 1.1], lambda r: r >= 1), verdict([0.9, 1.1], lambda r: r >= 1)
    ('met', 'not supported by the spread')
    """
    hits = [meets(v) for v in values]
    if all(hits):
        return "met"
    if not any(hits):
        return "MISSED"
    return "not supported by the spread"


def usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


#: glibc's ``mallopt`` parameters: the top of the heap is never trimmed below this, and
#: blocks of this size or more come from ``mmap`` (both fixed: no dynamic threshold)
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
PINNED_BYTES = 1 << 28


def pin_allocator() -> str:
    """Fix glibc's trim and ``mmap`` thresholds for this process (see the module); says
    what it did, or why it could not."""
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name)
        done = libc.mallopt(M_TRIM_THRESHOLD, PINNED_BYTES) == 1 and \
            libc.mallopt(M_MMAP_THRESHOLD, PINNED_BYTES) == 1
    except (OSError, AttributeError):  # not glibc: nothing to pin, nothing that moves
        return f"allocator: not pinned ({name or 'no C library'} has no mallopt)"
    if not done:
        return "allocator: not pinned (mallopt refused the thresholds)"
    return f"allocator: glibc trim and mmap thresholds pinned at {PINNED_BYTES >> 20} MiB"


def minor_faults() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def faulting(measure: Callable[[], float], faults: list[float], per: int,
             ) -> Callable[[], float]:
    """``measure``, keeping the minor faults of each call divided by ``per`` in ``faults``."""
    def run() -> float:
        before = minor_faults()
        value = measure()
        faults.append((minor_faults() - before) / per)
        return value
    return run


def _calibrate(target: float = 1e-3) -> int:
    """The array size whose ``_work`` takes about ``target`` seconds here and now."""
    a = np.linspace(0.0, 1.0, SIZE)
    began = time.perf_counter()
    for _ in range(50):
        _work(a)
    took = (time.perf_counter() - began) / 50
    return max(1_000, round(SIZE * target / took))


def chain_section(rounds: int, budget: float) -> None:
    sequential, threaded = _PetriflowChain("sequential"), _PetriflowChain("threaded")
    one_by_one = _PetriflowChain("sequential", fused=False)
    contenders: dict[str, Callable[[], float]] = {
        "petriflow sequential": lambda: sequential.rate(budget),
        "petriflow threaded": lambda: threaded.rate(budget),
        "petriflow sequential, fused=False": lambda: one_by_one.rate(budget),
    }
    pushers = {"direct calls": direct_pusher()}
    for name, (module, make) in PEERS.items():
        if _installed(module):
            pushers[f"{name} {version(module)}"] = make()
        else:
            print(f"  {name}: skipped, '{module}' is not installed (pip install {module})")
    for name, push in pushers.items():
        push(1_000)  # warm up
        contenders[name] = lambda push=push: _rate_of(push, budget)  # type: ignore[misc]
    rates = interleave(contenders, rounds)
    threaded.rt.close()
    base = rates["petriflow sequential"]
    print(f"{CHAIN}-node chain of trivial functions, messages/s, {rounds} interleaved rounds "
          f"of {budget:.2f} s each:")
    width = max(len(n) for n in rates)
    for name, values in rates.items():
        ratios = [v / b for v, b in zip(values, base, strict=True)]
        against = "" if name == "petriflow sequential" else \
            f"; against petriflow sequential {ratio_text(ratios)}"
        print(f"  {name.ljust(width)}  {spread(values)}{against}")
    firings = [r * sequential.firings for r in base]
    print(f"  sequential firings/s ({sequential.firings:.0f} a message): {spread(firings)} "
          f"(target >= 100,000/s: {verdict(firings, lambda f: f >= 100_000)})")
    streamz = next((n for n in rates if n.startswith("streamz ")), None)
    if streamz is not None:
        ratios = [b / s for b, s in zip(base, rates[streamz], strict=True)]
        print(f"  sequential / streamz: {ratio_text(ratios)} "
              f"(target >= x1: {verdict(ratios, lambda r: r >= 1.0)})")
    else:
        print("  sequential / streamz: streamz is not installed, the target is not measured")
    ratios = [t / b for t, b in zip(rates["petriflow threaded"], base, strict=True)]
    print(f"  threaded / sequential: {ratio_text(ratios)} "
          f"(target >= x0.9: {verdict(ratios, lambda r: r >= 0.9)})")


def overhead_section(rounds: int, iterations: int) -> None:
    rt = Runtime(pipeline(), record=False)
    _runtime_pipeline(rt, 5)
    _direct_pipeline(5)
    faults: dict[str, list[float]] = {"direct": [], "runtime": []}
    seconds = interleave({
        "direct": faulting(lambda: _direct_pipeline(iterations), faults["direct"], iterations),
        "runtime": faulting(lambda: _runtime_pipeline(rt, iterations), faults["runtime"],
                            iterations)}, rounds)
    direct, runtime = seconds["direct"], seconds["runtime"]
    over = [r / d - 1.0 for d, r in zip(direct, runtime, strict=True)]
    nodes = STAGES + 2
    print(f"pipeline of {nodes} numpy nodes (about {min(direct) / nodes * 1e3:.2f} ms each), "
          f"{rounds} interleaved rounds of {iterations} iterations, ms per iteration:")
    for name, values in seconds.items():
        print(f"  {name.ljust(8)}  {spread([v * 1e3 for v in values], '{:.3f}', lower=True)}; "
              f"minor faults an iteration: median {statistics.median(faults[name]):,.0f}")
    if min(over) < -0.03:
        # the runtime makes the very calls of the direct loop and more: a round in which it
        # is faster by more than the target says the noise is larger than the 3% to resolve
        judged = "not supported by the spread: a round has the runtime faster than the " \
                 "calls it makes by more than 3%, which is noise"
    else:
        judged = verdict(over, lambda o: o < 0.03)
    print(f"  overhead: median {statistics.median(over):+.2%} (range {min(over):+.2%} to "
          f"{max(over):+.2%}; best runtime against best direct "
          f"{min(runtime) / min(direct) - 1:+.2%}) (target < 3%: {judged})")
    # what the runtime itself adds, apart from how its numpy calls fare in the cache: the
    # same pipeline on arrays too small to take time, the difference per node run
    own = _own_cost(rounds, iterations * 20)
    share = statistics.median(own) / (statistics.median(direct) / nodes)
    print(f"  the runtime's own cost (the same pipeline on {TINY}-element arrays, runtime minus "
          f"direct): {spread([o * 1e6 for o in own], '{:.1f}', lower=True)} us a node run, "
          f"{share:.2%} of a node's median time above")


#: the array size at which the pipeline's numpy work takes next to nothing
TINY = 16


def _own_cost(rounds: int, iterations: int) -> list[float]:
    """Seconds per node run the runtime adds to the pipeline's calls, on tiny arrays."""
    global SIZE
    size, SIZE = SIZE, TINY
    try:
        rt = Runtime(pipeline(), record=False)
        _runtime_pipeline(rt, 50)
        seconds = interleave({"direct": lambda: _direct_pipeline(iterations),
                              "runtime": lambda: _runtime_pipeline(rt, iterations)}, rounds)
    finally:
        SIZE = size
    return [(r - d) / (STAGES + 2)
            for d, r in zip(seconds["direct"], seconds["runtime"], strict=True)]


def _bare_threads_seconds(width: int, iterations: int) -> float:
    """The ceiling: the branches' work on plain threads, ``width`` a round, each round
    waiting for all of them (as the source waits for every branch's notification)."""
    began = time.perf_counter()
    for _ in range(iterations):
        threads = [threading.Thread(target=heavy.function, args=(0,)) for _ in range(width)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
    return time.perf_counter() - began


def speed_up_section(rounds: int, iterations: int) -> None:
    """The target is for two branches on two cores; four show what a barrier per message
    costs when the branches outnumber the cores (bare threads pay it too)."""
    cores = usable_cores()
    for width in (2, 4):
        runtimes = {s: Runtime(branches(width), scheduler=s, record=False)  # type: ignore[arg-type]
                    for s in ("sequential", "threaded")}
        for rt in runtimes.values():
            rt.run(steps=200)
        faults: dict[str, list[float]] = {s: [] for s in (*runtimes, "bare threads")}
        contenders = {s: faulting(lambda rt=rt: _branch_seconds(rt, iterations),  # type: ignore[misc]
                                  faults[s], iterations) for s, rt in runtimes.items()}
        contenders["bare threads"] = faulting(
            lambda width=width: _bare_threads_seconds(width, iterations),  # type: ignore[misc]
            faults["bare threads"], iterations)
        seconds = interleave(contenders, rounds)
        for rt in runtimes.values():
            rt.close()
        sequential = seconds["sequential"]
        print(f"{width} parallel GIL-releasing branches, {rounds} interleaved rounds of "
              f"{iterations} iterations, seconds:")
        for name, values in seconds.items():
            print(f"  {name.ljust(12)}  {spread(values, '{:.3f}', lower=True)}; minor faults "
                  f"an iteration: median {statistics.median(faults[name]):,.0f}")
        bare = [s / b for s, b in zip(sequential, seconds["bare threads"], strict=True)]
        ratios = [s / t for s, t in zip(sequential, seconds["threaded"], strict=True)]
        if max(ratios) > cores:
            judged = f"not supported by the spread: a round shows more than the {cores} " \
                     f"usable cores allow, which is noise"
        elif width != 2:
            judged = "no target: more branches than the target's two"
        else:
            judged = verdict(ratios, lambda r: r >= 1.7)
        print(f"  bare threads over sequential (the ceiling here): {ratio_text(bare)}")
        print(f"  speed-up threaded over sequential: {ratio_text(ratios)} on {cores} usable "
              f"cores (target >= x1.7: {judged})")


def main(argv: Sequence[str] | None = None) -> None:
    global SIZE
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0] if __doc__ else None)
    parser.add_argument("--quick", action="store_true", help="short rounds (about 20 s)")
    parser.add_argument("--rounds", type=int, default=None,
                        help="interleaved rounds of each comparison (at least 5)")
    parser.add_argument("--no-pin", action="store_true",
                        help="leave glibc's allocator thresholds dynamic (see the module)")
    args = parser.parse_args(argv)
    print("allocator: not pinned (--no-pin)" if args.no_pin else pin_allocator())
    # other processes take cores from the threaded figures: say how many were busy
    print(f"machine: {usable_cores()} usable cores, load average {os.getloadavg()[0]:.2f} "
          f"at the start")
    rounds = max(5, args.rounds or (5 if args.quick else 7))
    SIZE = _calibrate()
    if args.quick:
        chain_section(rounds, 0.15)
        latency_section(rounds, 0.3)
        overhead_section(rounds, 30)
        speed_up_section(rounds, 10)
    else:
        chain_section(rounds, 0.6)
        latency_section(rounds, 1.0)
        overhead_section(rounds, 120)
        speed_up_section(rounds, 30)


if __name__ == "__main__":
    main()
