"""A seeded SDF+ graph of 40 nodes with events, slots, maybe outputs and an FSM, and a
benchmark deciding deadlock freedom, 1-safety and FSM equivalence on it.

Run ``python benchmarks/sdf40.py`` (``--nodes 40 --seed 0``; ``--rounds 3`` interleaved
rounds; ``--timeout 60`` per check).  The graph (:func:`build`):

* one source ``src`` (a clock), then ``nodes - 1`` nodes in layers, each with one or two
  inputs from outputs of earlier nodes (so the synchronous sub-graph is acyclic, every
  input has its one connection); a few nodes' outputs are ``maybe`` (a message or ``⊥``);
* ``n_events`` nodes of the data flow report with one of two events (``ok`` or ``bad``,
  a group: at most one per run, maybe none); an FSM ``mode`` walks through ``n_events``
  states, state ``k`` waiting for node ``k``'s ``ok`` to move on and falling back to the
  first state on its ``bad``; it arms node ``k``'s slot ``arm`` on entry.

Everything is seeded: the same ``--seed`` gives the same graph.  The benchmark runs each
check reduced (the default) and unreduced (``reduce=False`` for the equivalence, the full
breadth-first explorer for deadlock and safety) in the same run, interleaved, and prints
best, median and spread of the rounds.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from petriflow.graph import Event, Graph, Input, Node, Output, slot


def _node_type(name: str, inputs: int, emits: str, events: bool) -> type[Node]:
    """A node type with ``inputs`` int inputs, one int output, and with ``events`` a slot
    ``arm`` and the exclusive events ``ok`` and ``bad`` of its processing."""
    ns: dict[str, Any] = {"__module__": __name__, "__doc__": f"Generated node {name}."}
    for i in range(inputs):
        ns[f"x{i}"] = Input(int)
    ns["out"] = Output(int, emits=emits)
    names = ", ".join(f"x{i}" for i in range(inputs))
    code = f"def process(self{', ' if names else ''}{names}):\n    return 0\n"
    scope: dict[str, Any] = {}
    exec(code, scope)  # the processing signature must name the inputs
    ns["process"] = scope["process"]
    if events:
        ns["arm"] = slot(lambda self, message: None)
        ns["ok"] = Event(triggered_by="process", group="report")
        ns["bad"] = Event(triggered_by="process", group="report")
    return type(name, (Node,), ns)


def build(nodes: int = 40, seed: int = 0, *, n_events: int = 3, n_maybe: int = 3) -> Graph:
    """The generated SDF+ graph with its FSM ``mode`` (module documentation)."""
    if nodes < n_events + 2:
        raise ValueError(f"{nodes} nodes cannot hold {n_events} reporting nodes and a source")
    rng = random.Random(seed)
    g = Graph(f"sdf{nodes}_seed{seed}", level="sdf+")
    handles = {"src": g.add(_node_type("Clock", 0, "always", False), "src")}
    made = ["src"]
    maybe = set(rng.sample(range(1, nodes), n_maybe))
    reporting = sorted(rng.sample(range(nodes // 2, nodes), n_events))
    for i in range(1, nodes):
        k = f"n{i}"
        sources = rng.sample(made[-6:], min(len(made[-6:]), rng.choice((1, 1, 2))))
        node_type = _node_type(f"N{i}", len(sources), "maybe" if i in maybe else "always",
                               i in reporting)
        handles[k] = g.add(node_type, k)
        for j, src in enumerate(sources):
            g.connect(f"{src}.out", f"{k}.x{j}")
        made.append(k)
    states = [f"s{j}" for j in range(n_events)]
    fsm = g.fsm("mode", states=states, initial=states[0])
    for j, i in enumerate(reporting):
        node = handles[f"n{i}"]
        fsm.on_entry(states[j], node["arm"])
        fsm.transition(states[j], states[(j + 1) % n_events], on=node["ok"], name=f"ok{j}")
        if j:
            fsm.transition(states[j], states[0], on=node["bad"], name=f"bad{j}")
    return g


def _timed(fn: Any) -> tuple[float, Any]:
    started = time.perf_counter()
    result = fn()
    return time.perf_counter() - started, result


def main(argv: list[str] | None = None) -> int:
    from petriflow.check import check_deadlock, check_safe
    from petriflow.compile import compile_graph
    from petriflow.equiv import check_fsm_equivalence

    parser = argparse.ArgumentParser(description=__doc__.partition("\n\n")[0])
    parser.add_argument("--nodes", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=60.0)
    args = parser.parse_args(argv)
    graph = build(args.nodes, args.seed)
    net = compile_graph(graph, colours=True)
    fsm = graph.fsms["mode"]
    print(f"{graph.name}: {len(graph.nodes)} nodes, {len(graph.connections)} connections, "
          f"net {len(net.places)} places, {len(net.transitions)} transitions")
    checks = {
        "deadlock": lambda: check_deadlock(net, timeout=args.timeout),
        "safe": lambda: check_safe(net, timeout=args.timeout),
        "fsm-equivalence (reduced)": lambda: check_fsm_equivalence(
            fsm, graph, timeout=args.timeout),
        "fsm-equivalence (unreduced)": lambda: check_fsm_equivalence(
            fsm, graph, timeout=args.timeout, reduce=False),
    }
    times: dict[str, list[float]] = {name: [] for name in checks}
    answers: dict[str, Any] = {}
    for _ in range(args.rounds):
        for name, fn in checks.items():  # interleaved: one of each per round
            seconds, result = _timed(fn)
            times[name].append(seconds)
            answers[name] = result
    for name, runs in times.items():
        r = answers[name]
        print(f"{name:30} {r.verdict.value:12} best {min(runs):7.2f} s  median "
              f"{statistics.median(runs):7.2f} s  range {max(runs) - min(runs):6.2f} s  "
              f"({r.stats.states} states, {r.stats.method})")
    reduced, full = (times["fsm-equivalence (reduced)"], times["fsm-equivalence (unreduced)"])
    full_answer = answers["fsm-equivalence (unreduced)"]
    if full_answer.inconclusive:
        print(f"unreduced equivalence: inconclusive within {args.timeout:g} s "
              f"({full_answer.reason}); no ratio")
    else:
        print(f"equivalence, unreduced / reduced (median): "
              f"{statistics.median(full) / statistics.median(reduced):.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
