"""petriflow deployed on dora-rs against plain dora dataflows of the same Python functions.

Measured in the same run, interleaved (plain, petriflow, plain, petriflow ...), each run a
fresh ``dora run`` of ``--seconds`` seconds; rates are counted inside the receiving node
between its first and last message, so start-up is not in them.

* **ping-pong**: a message forward and an acknowledgement back between two processes
  (plain dora: two nodes with queue size 1 and backpressure), against petriflow's two
  parts (a source and a sink), whose every message crosses forward as the connection's
  token and comes back as its notification.  Reported: microseconds per crossing message.
* **chain**: ten Python stages in ten processes.  Plain dora with its default inputs (the
  source sends as fast as it can; a full queue drops the oldest message) against
  petriflow's ten-node chain deployed one node per part.  Reported: messages/s at the sink
  and messages lost (sequence numbers the sink never saw, up to the last it saw).
* **pipelined chain**: the same ten-node chain with every connection pipelined
  (SEMANTICS.md section 11, ``Graph(..., pipelined=True)``), deployed the same way and run
  in the same rounds (plain, petriflow, petriflow pipelined): in the default semantics a
  chain carries one message at a time, pipelined every stage works on its own message.

    python benchmarks/bench_dora.py            # 3 rounds (about 8 minutes on 2 cores)
    python benchmarks/bench_dora.py --rounds 1 # about 3 minutes

Ratios are petriflow over plain dora; best, median and spread (max - min) over the rounds.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PING = textwrap.dedent('''
    import json, sys, time
    from dora import Node
    node = Node()
    stamps = []
    end = time.monotonic() + float(sys.argv[1])
    node.send_output("out", b"x" * 8)
    while time.monotonic() < end:
        ev = node.next(timeout=5)
        if ev is None or ev["type"] != "INPUT":
            break
        stamps.append(time.perf_counter())
        node.send_output("out", b"x" * 8)
    json.dump({"n": len(stamps), "t": stamps[-1] - stamps[0]}, open(sys.argv[2], "w"))
''')
PONG = textwrap.dedent('''
    from dora import Node
    node = Node()
    for ev in node:
        if ev["type"] == "INPUT":
            node.send_output("out", ev["value"])
''')
CHAIN_SOURCE = textwrap.dedent('''
    import sys, time
    import pyarrow as pa
    from dora import Node
    node = Node()
    end = time.monotonic() + float(sys.argv[1])
    i = 0
    while time.monotonic() < end:
        node.send_output("out", pa.array([i]))
        i += 1
''')
CHAIN_STAGE = textwrap.dedent('''
    from dora import Node
    node = Node()
    for ev in node:
        if ev["type"] == "INPUT":
            node.send_output("out", ev["value"])
''')
CHAIN_SINK = textwrap.dedent('''
    import json, sys, time
    from dora import Node
    node = Node()
    seen, stamps = set(), []
    for ev in node:
        if ev["type"] == "INPUT":
            seen.add(ev["value"][0].as_py())
            stamps.append(time.perf_counter())
    top = max(seen) if seen else -1
    json.dump({"n": len(stamps), "t": stamps[-1] - stamps[0], "lost": top + 1 - len(seen)},
              open(sys.argv[1], "w"))
''')

GRAPH = textwrap.dedent('''
    import atexit, json, os, time
    from petriflow.graph import Graph, Input, Node, Output, node

    class Source(Node):
        out = Output(int)
        def __init__(self, **p):
            super().__init__(**p)
            self.i = -1
        def process(self):
            self.i += 1
            return self.i

    @node
    def stage(x: int) -> int:
        return x

    class Sink(Node):
        x = Input(int)
        def __init__(self, **p):
            super().__init__(**p)
            self.seen, self.stamps = [], []
            atexit.register(self.dump)
        def process(self, x):
            self.seen.append(x)
            self.stamps.append(time.perf_counter())
        def dump(self):
            if self.stamps:
                top = max(self.seen)
                with open(os.environ["BENCH_OUT"], "w") as f:
                    json.dump({"n": len(self.stamps), "t": self.stamps[-1] - self.stamps[0],
                               "lost": top + 1 - len(set(self.seen))}, f)

    STAGES = int(os.environ.get("BENCH_STAGES", "0"))
    graph = Graph("bench", pipelined=os.environ.get("BENCH_PIPELINED") == "1")
    prev = graph.add(Source, "source").out
    for i in range(STAGES):
        s = graph.add(stage, f"s{i}")
        graph.connect(prev, s.x)
        prev = s.out
    graph.connect(prev, graph.add(Sink, "sink").x)
''')


def _node(i: str, path: str, args: str, inputs: dict[str, str], outputs: list[str],
          queue: str = "") -> str:
    lines = [f"  - id: {i}", f"    path: {path}", f'    args: "{args}"']
    if outputs:
        lines.append(f"    outputs: [{', '.join(outputs)}]")
    if inputs:
        lines.append("    inputs:")
        lines += [f"      {k}: {{source: {v}{queue}}}" if queue else f"      {k}: {v}"
                  for k, v in inputs.items()]
    return "\n".join(lines)


def _dora(folder: Path, yml: str, timeout: float) -> None:
    (folder / "df.yml").write_text(yml)
    with (folder / "dora.log").open("w") as log:
        proc = subprocess.Popen(["dora", "run", "df.yml"], cwd=folder, stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True)
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def plain_pingpong(folder: Path, seconds: float) -> dict[str, float]:
    (folder / "ping.py").write_text(PING)
    (folder / "pong.py").write_text(PONG)
    q = ", queue_size: 1, queue_policy: backpressure"
    yml = "nodes:\n" + "\n".join([
        _node("ping", "ping.py", f"{seconds} {folder / 'res.json'}", {"back": "pong/out"},
              ["out"], q),
        _node("pong", "pong.py", "", {"x": "ping/out"}, ["out"], q)]) + "\n"
    _dora(folder, yml, seconds + 60)
    return json.loads((folder / "res.json").read_text())


def plain_chain(folder: Path, seconds: float, stages: int) -> dict[str, float]:
    (folder / "src.py").write_text(CHAIN_SOURCE)
    (folder / "stage.py").write_text(CHAIN_STAGE)
    (folder / "sink.py").write_text(CHAIN_SINK)
    nodes = [_node("src", "src.py", str(seconds), {}, ["out"])]
    prev = "src/out"
    for i in range(stages):
        nodes.append(_node(f"s{i}", "stage.py", "", {"x": prev}, ["out"]))
        prev = f"s{i}/out"
    nodes.append(_node("sink", "sink.py", str(folder / "res.json"), {"x": prev}, []))
    _dora(folder, "nodes:\n" + "\n".join(nodes) + "\n", seconds + 60)
    return json.loads((folder / "res.json").read_text())


def petriflow_run(folder: Path, seconds: float, stages: int,
                  pipelined: bool = False) -> dict[str, float]:
    graph = folder / "graph.py"
    graph.write_text(GRAPH)
    names = ["source", *(f"s{i}" for i in range(stages)), "sink"]
    (folder / "parts.toml").write_text("".join(f'{n} = ["{n}"]\n' for n in names))
    out = folder / "res.json"
    piped = "1" if pipelined else "0"
    subprocess.run([sys.executable, "-m", "petriflow", "deploy", str(graph), "--parts",
                    str(folder / "parts.toml"), "-o", str(folder / "df.yml"), "--records",
                    str(folder / "records"), "--duration", str(seconds),
                    "--env", f"PYTHONPATH={ROOT}", "--env", f"BENCH_OUT={out}",
                    "--env", f"BENCH_STAGES={stages}", "--env", f"BENCH_PIPELINED={piped}"],
                   cwd=ROOT, check=True, capture_output=True,
                   env={**os.environ, "BENCH_STAGES": str(stages), "BENCH_PIPELINED": piped})
    with (folder / "dora.log").open("w") as log:
        proc = subprocess.Popen(["dora", "run", "df.yml"], cwd=folder, stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True)
    try:
        proc.wait(timeout=seconds + 90)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    if not out.exists():
        log = (folder / "dora.log").read_text(errors="replace")
        errors = [line for line in log.splitlines() if "error" in line.lower()]
        raise SystemExit("the petriflow dataflow measured nothing:\n" + "\n".join(errors[-8:]))
    return json.loads(out.read_text())


def _stats(values: list[float], low: bool = False) -> str:
    best = min(values) if low else max(values)
    return (f"best {best:8.1f}  median {statistics.median(values):8.1f}  "
            f"spread {max(values) - min(values):7.1f}")


def _ratio(values: list[float]) -> str:
    return (f"best {max(values):.2f}  median {statistics.median(values):.2f}  "
            f"spread {max(values) - min(values):.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=5.0, help="of each ping-pong run")
    parser.add_argument("--chain-seconds", type=float, default=25.0,
                        help="of each chain run (dora sets each of a chain's 18 links up "
                        "with its first message, most of a second each on a loaded machine)")
    parser.add_argument("--stages", type=int, default=8,
                        help="stages between source and sink in the chain (8: ten nodes)")
    parser.add_argument("--only", choices=("pingpong", "chain"),
                        help="measure one of the two")
    args = parser.parse_args()
    ping: dict[str, list[float]] = {"plain": [], "petriflow": [], "ratio": []}
    chain: dict[str, list[float]] = {"plain": [], "petriflow": [], "ratio": [], "piped": [],
                                     "piped/plain": [], "piped/unpiped": []}
    lost: dict[str, list[int]] = {"plain": [], "petriflow": [], "piped": []}
    for r in range(args.rounds):
        line = [f"round {r + 1}:"]
        if args.only != "chain":
            with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
                plain = plain_pingpong(Path(a), args.seconds)
                ours = petriflow_run(Path(b), args.seconds, 0)
            us_plain = 1e6 * plain["t"] / max(plain["n"] - 1, 1)
            us_ours = 1e6 * ours["t"] / max(ours["n"] - 1, 1)
            ping["plain"].append(us_plain)
            ping["petriflow"].append(us_ours)
            ping["ratio"].append(us_ours / us_plain)
            line.append(f"ping-pong {us_plain:.0f} µs plain, {us_ours:.0f} µs petriflow;")
        if args.only != "pingpong":
            with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b, \
                    tempfile.TemporaryDirectory() as c:
                plain = plain_chain(Path(a), args.chain_seconds, args.stages)
                ours = petriflow_run(Path(b), args.chain_seconds, args.stages)
                piped = petriflow_run(Path(c), args.chain_seconds, args.stages, pipelined=True)
            rate_plain = (plain["n"] - 1) / plain["t"]
            rate_ours = (ours["n"] - 1) / ours["t"]
            rate_piped = (piped["n"] - 1) / piped["t"]
            chain["plain"].append(rate_plain)
            chain["petriflow"].append(rate_ours)
            chain["ratio"].append(rate_ours / rate_plain)
            chain["piped"].append(rate_piped)
            chain["piped/plain"].append(rate_piped / rate_plain)
            chain["piped/unpiped"].append(rate_piped / rate_ours)
            lost["plain"].append(int(plain["lost"]))
            lost["petriflow"].append(int(ours["lost"]))
            lost["piped"].append(int(piped["lost"]))
            line.append(f"chain {rate_plain:.0f}/s plain (lost {plain['lost']} of "
                        f"{plain['n'] + plain['lost']}), {rate_ours:.0f}/s petriflow (lost "
                        f"{ours['lost']}), {rate_piped:.0f}/s pipelined (lost "
                        f"{piped['lost']})")
        print(" ".join(line), flush=True)
    if ping["ratio"]:
        print(f"\nping-pong, µs per crossing message (lower is better), {args.rounds} rounds:")
        print(f"  plain dora  : {_stats(ping['plain'], low=True)}")
        print(f"  petriflow   : {_stats(ping['petriflow'], low=True)}")
        print(f"  ratio p/d   : best {min(ping['ratio']):.2f}  median "
              f"{statistics.median(ping['ratio']):.2f}  spread "
              f"{max(ping['ratio']) - min(ping['ratio']):.2f}  (target: within 1.5)")
    if chain["ratio"]:
        print(f"\n{args.stages + 2}-node chain, messages/s at the sink (higher is better):")
        print(f"  plain dora  : {_stats(chain['plain'])}  lost {lost['plain']}")
        print(f"  petriflow   : {_stats(chain['petriflow'])}  lost {lost['petriflow']}")
        print(f"  pipelined   : {_stats(chain['piped'])}  lost {lost['piped']}")
        print(f"  ratio p/d   : {_ratio(chain['ratio'])}  (target: at least 0.8)")
        print(f"  pipelined/d : {_ratio(chain['piped/plain'])}  (target: at least 0.8)")
        print(f"  pipelined/p : {_ratio(chain['piped/unpiped'])}  (pipelined over the "
              f"default semantics, both deployed)")


if __name__ == "__main__":
    main()
