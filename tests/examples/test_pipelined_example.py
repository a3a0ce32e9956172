"""examples/pipelined.py: both chains prove deadlock-free and safe, and differ as drawn."""

from __future__ import annotations

from pathlib import Path

from petriflow.check import check_deadlock, check_safe
from petriflow.compile import compile_graph
from petriflow.graph import load_graphs

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "pipelined.py"


def test_the_plain_and_the_pipelined_chain_prove_and_differ_only_in_notifications() -> None:
    graphs = dict(load_graphs(EXAMPLE))
    assert set(graphs) == {"plain", "pipelined"}
    nets = {name: compile_graph(g, colours=True) for name, g in graphs.items()}
    for net in nets.values():
        assert check_deadlock(net).holds and check_safe(net).holds
    plain, piped = nets["plain"], nets["pipelined"]
    gone = {p.name for p in plain.places} - {p.name for p in piped.places}
    assert gone == {"detect/notify", "show/notify"}
    post = {piped.places[p].name for p, _ in piped.post[piped.transition_id("detect/ti[B]")]}
    assert "grab.out->detect.frame/nin" in post
