"""Long recorded runs: resident memory, record size and replay speed against the run.

Run with ``python benchmarks/bench_record.py`` (the full measurement: two one-hour
simulated-clock runs of the PATSY mission graph, streamed and unrecorded, each about
10-30 minutes of wall time on a busy 2-core machine) or ``--sim-seconds 180`` (a few
minutes; ``--quick``: 120 s and fewer rounds).  Prints:

1. **PATSY, streamed.**  ``examples/patsy_mission.py``'s graph on a simulated clock with
   ``Runtime(record=path)`` (what ``petriflow run --sim-clock --record FILE`` does),
   run on past the mission's end for ``--sim-seconds`` simulated seconds, in a child process
   whose resident memory (VmRSS) is sampled every 10 simulated seconds.  Target: resident
   memory flat after the first minute: the record's share of the growth (the streamed
   run's growth less that of the same run unrecorded, in a third child: the simulator
   keeps a trajectory log of its own) within 2 MiB at every sample; record under 2 bytes a
   firing.
   Baseline, in its own child process and interleaved: the same run keeping the record in
   memory (``record=True``) for the first ``--baseline-seconds`` and writing it as JSON
   (``petriflow-record/1``) at the end, as ``petriflow run --record`` did before.
2. **Replay speed against the run.**  The run's firings/s (wall) per 10-second piece (best,
   median, range), and ``replay(nets, open_record(path))`` of the whole record in
   ``--rounds`` rounds (best, median, range); the ratio replay/run per round against the
   run's median piece.  Target: at least 1x.  Baseline: the old replay (``nets.fire`` on
   every firing) on the record's first firings, interleaved with the new one on the same
   firings.
3. **A 2-node graph** (a trivial source feeding a sink, the issue's example, as fast as it
   can fire): run firings/s and replay firings/s in interleaved rounds, bytes a firing.

A target is ``met`` only when every round meets it, ``MISSED`` when none does, and ``not
supported by the spread`` otherwise (``benchmarks/README.md``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # this checkout's petriflow, in the children too
#: simulated seconds between two samples of the child's memory and firings
PIECE = 10.0


def _rss() -> int:
    """This process's resident memory in bytes."""
    with open("/proc/self/statm") as file:
        return int(file.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def child(mode: str, seconds: float, path: str) -> None:
    """Run PATSY for ``seconds`` simulated seconds; print one JSON line per piece."""
    sys.path.insert(0, str(ROOT / "examples"))
    import patsy_mission

    from petriflow.runtime import Runtime, SimClock, save_record

    graph, _ = patsy_mission.build(echo=None)
    record: bool | str = path if mode == "streamed" else mode == "memory"
    rt = Runtime(graph, clock=SimClock(), record=record)
    done = 0.0
    while done < seconds:
        began = time.perf_counter()
        before = rt.steps
        rt.run(duration=PIECE)
        done += PIECE
        wall = time.perf_counter() - began
        print(json.dumps({"sim": done, "steps": rt.steps, "piece": rt.steps - before,
                          "wall": wall, "rss": _rss()}), flush=True)
    began = time.perf_counter()
    if mode == "streamed":
        rt.close()
    elif mode == "memory":
        save_record(rt.record, path)  # type: ignore[arg-type]
    else:
        Path(path).write_bytes(b"")
    print(json.dumps({"saved": time.perf_counter() - began, "rss": _rss(),
                      "steps": rt.steps, "bytes": os.path.getsize(path)}), flush=True)


def _spawn(mode: str, seconds: float, path: Path) -> list[dict[str, Any]]:
    out = subprocess.run([sys.executable, __file__, "--child", mode, str(seconds), str(path)],
                         check=True, capture_output=True, text=True, cwd=ROOT)
    return [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]


def _spread(values: list[float], unit: str = "", scale: float = 1.0) -> str:
    vs = [v * scale for v in values]
    return (f"best {max(vs):,.0f}{unit}, median {statistics.median(vs):,.0f}{unit} "
            f"(range {min(vs):,.0f}-{max(vs):,.0f}, {len(vs)} runs)")


def _verdict(rounds: list[bool]) -> str:
    if all(rounds):
        return "met"
    if not any(rounds):
        return "MISSED"
    return "not supported by the spread"


def _nets_and_record(path: Path) -> tuple[Any, Any]:
    sys.path.insert(0, str(ROOT / "examples"))
    import patsy_mission

    from petriflow.compile import compile_graph
    from petriflow.runtime import open_record

    graph, _ = patsy_mission.build(echo=None)
    return compile_graph(graph, colours=True), open_record(path)


def _old_replay(net: Any, firings: list[str]) -> float:
    """Seconds the replay before this change (``nets.fire`` on each firing) takes."""
    from petriflow.nets import Marking, fire

    began = time.perf_counter()
    marking = Marking(net.initial)
    for name in firings:
        marking = fire(net, marking, name)
    return time.perf_counter() - began


def patsy(args: argparse.Namespace, tmp: Path) -> None:
    from petriflow.runtime import Record, Segment, replay

    print(f"1. PATSY on a simulated clock, {args.sim_seconds:.0f} s streamed; baseline "
          f"{args.baseline_seconds:.0f} s in memory + JSON")
    streamed_path, json_path = tmp / "patsy.pfr", tmp / "patsy.json"
    began = time.perf_counter()
    base = _spawn("memory", args.baseline_seconds, json_path)
    streamed = _spawn("streamed", args.sim_seconds, streamed_path)
    # the same run unrecorded: what grows without any record (the simulator's own logs)
    control = _spawn("none", args.sim_seconds, tmp / "none")
    print(f"   (children took {time.perf_counter() - began:.0f} s of wall time)")
    pieces, end = streamed[:-1], streamed[-1]
    bpieces, bend = base[:-1], base[-1]
    minute = next(p for p in pieces if p["sim"] >= 60.0)
    growth = max(p["rss"] for p in pieces) - minute["rss"]
    later = pieces[pieces.index(minute) + 1:] or [minute]
    slope = (later[-1]["rss"] - minute["rss"]) / max(1, later[-1]["steps"] - minute["steps"])
    bminute = next((p for p in bpieces if p["sim"] >= 60.0), bpieces[-1])
    bslope = (bpieces[-1]["rss"] - bminute["rss"]) / max(1, bpieces[-1]["steps"]
                                                          - bminute["steps"])
    mib = 1 << 20
    print(f"   streamed: {end['steps']:,} firings; RSS {minute['rss'] / mib:.1f} MiB at 60 s, "
          f"max {max(p['rss'] for p in pieces) / mib:.1f} MiB, end {pieces[-1]['rss'] / mib:.1f}"
          f" MiB: growth after the first minute {growth / mib:+.1f} MiB "
          f"({slope:+.2f} B/firing)")
    print(f"   baseline: {bend['steps']:,} firings; RSS {bminute['rss'] / mib:.1f} MiB at "
          f"{bminute['sim']:.0f} s, {bpieces[-1]['rss'] / mib:.1f} MiB at "
          f"{bpieces[-1]['sim']:.0f} s ({bslope:+.2f} B/firing), "
          f"{bend['rss'] / mib:.1f} MiB after writing JSON")
    per_hour = bslope * end["steps"] / mib
    print(f"   the baseline's growth over the streamed run's firings would be "
          f"{per_hour:,.0f} MiB; streamed/baseline slope {slope / bslope:.3f}"
          if bslope > 0 else "   the baseline did not grow")
    cpieces = control[:-1]
    cminute = next(p for p in cpieces if p["sim"] >= 60.0)
    cgrowth = cpieces[-1]["rss"] - cminute["rss"]
    print(f"   unrecorded, the same run: RSS {cminute['rss'] / mib:.1f} MiB at 60 s, "
          f"{cpieces[-1]['rss'] / mib:.1f} MiB at the end: growth {cgrowth / mib:+.1f} MiB "
          f"without any record")
    # the record's share of the growth: the streamed run's growth since the first minute
    # less the unrecorded run's at the same simulated time (the runs are the same: seeded,
    # simulated clock); flat when it stays within 2 MiB at every sample
    shares = [(p["rss"] - minute["rss"]) - (c["rss"] - cminute["rss"])
              for p, c in zip(later, cpieces[cpieces.index(cminute) + 1:], strict=False)]
    print(f"   the record's share of the growth after the first minute: "
          f"{min(shares) / mib:+.1f} to {max(shares) / mib:+.1f} MiB over {len(shares)} "
          f"samples; target flat (within 2 MiB at every sample): "
          f"{_verdict([abs(x) <= 2 * mib for x in shares])}")
    size = end["bytes"] / end["steps"]
    bsize = bend["bytes"] / bend["steps"]
    print(f"   record: {end['bytes']:,} bytes, {size:.3f} B/firing; baseline JSON "
          f"{bsize:.1f} B/firing (x{bsize / size:.0f}); target under 2 B/firing: "
          f"{'met' if size < 2 else 'MISSED'} (one file, no spread)")
    print(f"   closing the streamed record took {end['saved'] * 1e3:.0f} ms; writing the "
          f"baseline's JSON {bend['saved'] * 1e3:.0f} ms")

    print("2. replay against the run")
    run_rates = [p["piece"] / p["wall"] for p in pieces if p["wall"] > 0]
    run_median = statistics.median(run_rates)
    print(f"   run: firings/s per {PIECE:.0f} s piece: {_spread(run_rates)}")
    net, record = _nets_and_record(streamed_path)
    total = sum(h.firings for h in record.heads)
    head = list(next(record.numbers(0)).tolist())[:args.old_firings]
    names = [record.heads[0].transitions[t] for t in head]
    prefix = Record((Segment(net.name, tuple(names)),))
    rates, old, new = [], [], []
    for _ in range(args.rounds):
        began = time.perf_counter()
        replay(net, record)
        rates.append(total / (time.perf_counter() - began))
        old.append(len(names) / _old_replay(net, names))
        began = time.perf_counter()
        replay(net, prefix)
        new.append(len(names) / (time.perf_counter() - began))
    print(f"   replay of the whole record ({total:,} firings, streamed from disk): "
          f"{_spread(rates, ' firings/s')}")
    ratios = [r / run_median for r in rates]
    print(f"   replay/run (each round against the run's median piece): median "
          f"x{statistics.median(ratios):.1f} (range x{min(ratios):.1f}-x{max(ratios):.1f}); "
          f"target at least x1: {_verdict([r >= 1 for r in ratios])}")
    print(f"   baseline, nets.fire on each of the first {len(names):,} firings: "
          f"{_spread(old, ' firings/s')}; the new replay on the same firings: "
          f"{_spread(new, ' firings/s')}; new/old per round median "
          f"x{statistics.median(n / o for n, o in zip(new, old, strict=True)):,.0f}")


def two_nodes(args: argparse.Namespace, tmp: Path) -> None:
    from petriflow.compile import compile_graph
    from petriflow.graph import Graph, node
    from petriflow.runtime import Runtime, SimClock, open_record, replay

    @node
    def source() -> int:
        return 1

    @node
    def sink(x: int) -> None: ...

    g = Graph("two")
    a, b = g.add(source, "a"), g.add(sink, "b")
    g.connect(a.out, b.x)
    net = compile_graph(g, colours=True)
    rates: dict[str, list[float]] = {"streamed": [], "memory": [], "none": []}
    replays, sizes = [], []
    modes = list(rates)
    for i in range(args.rounds):
        for mode in modes[i % 3:] + modes[:i % 3]:  # the order rotates round by round
            path = tmp / f"two{i}.pfr"
            record: bool | Path = path if mode == "streamed" else mode == "memory"
            rt = Runtime(g, clock=SimClock(), record=record, seed=i)
            began = time.perf_counter()
            rt.run(steps=args.two_steps)
            rt.close()
            rates[mode].append(rt.steps / (time.perf_counter() - began))
            if mode == "streamed":
                on_disk = open_record(path)
                began = time.perf_counter()
                replay(net, on_disk)
                replays.append(rt.steps / (time.perf_counter() - began))
                sizes.append(path.stat().st_size / rt.steps)
    runs, kept = rates["streamed"], rates["memory"]
    ratios = [r / s for r, s in zip(replays, runs, strict=True)]
    print(f"3. two nodes, {args.two_steps:,} firings a round, streamed")
    print(f"   run, record streamed: {_spread(runs, ' firings/s')}")
    print(f"   run, record in memory: {_spread(kept, ' firings/s')}; not recorded: "
          f"{_spread(rates['none'], ' firings/s')}")
    cost = [s / k for s, k in zip(runs, kept, strict=True)]
    print(f"   streamed/in memory per round: median x{statistics.median(cost):.2f} (range "
          f"x{min(cost):.2f}-x{max(cost):.2f})")
    print(f"   replay: {_spread(replays, ' firings/s')}")
    print(f"   replay/run per round: median x{statistics.median(ratios):.1f} (range "
          f"x{min(ratios):.1f}-x{max(ratios):.1f}); target at least x1: "
          f"{_verdict([r >= 1 for r in ratios])}")
    print(f"   record: {statistics.median(sizes):.3f} B/firing (range {min(sizes):.3f}-"
          f"{max(sizes):.3f})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sim-seconds", type=float, default=3600.0)
    parser.add_argument("--baseline-seconds", type=float, default=180.0)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--old-firings", type=int, default=2000)
    parser.add_argument("--two-steps", type=int, default=300_000)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--child", nargs=3, metavar=("MODE", "SECONDS", "PATH"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.child[0], float(args.child[1]), args.child[2])
        return
    if args.quick:
        args.sim_seconds, args.baseline_seconds, args.rounds = 120.0, 90.0, 3
        args.two_steps = 100_000
    with tempfile.TemporaryDirectory() as tmp:
        patsy(args, Path(tmp))
        two_nodes(args, Path(tmp))


if __name__ == "__main__":
    main()
