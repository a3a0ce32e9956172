"""``petriflow check`` on the graph files of ``examples/``: the dissertation's examples.

The deadlock-free ones are proved (exit 0); figure 3.17 with pruning forced on the node
that has siblings is refuted (exit 1) with a trace that reads in graph terms, line by line.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from petriflow.cli import main
from tests.conftest import NO_DOT

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FIG = str(EXAMPLES / "figure_3_17.py")

#: The shortest trace into the deadlock of figure 3.17, as the CLI tells it.
FIG_TRACE = [
    "figure_3_17: deadlock   violated after 16 steps  (full search, 56 states)",
    "    1. camera started processing  (camera/ti)",
    "    2. camera processed, sending B on out  (camera/to[B:B])",
    "    3. connection camera.out->split.x took the message [B]  (camera.out->split.x/i[B])",
    "    4. connection camera.out->split.x delivered [B]  (camera.out->split.x/o[B])",
    "    5. split started processing, taking B on x  (split/ti[B])",
    "    6. split processed, sending ⊥ on a, B on b  (split/to[B:⊥,B])",
    "    7. connection split.b->join.y took the message [B]  (split.b->join.y/i[B])",
    "    8. connection split.b->join.y delivered [B]  (split.b->join.y/o[B])",
    "    9. connection split.a->relay.x took the message [⊥]  (split.a->relay.x/i[⊥])",
    "    10. connection split.a->relay.x delivered [⊥]  (split.a->relay.x/o[⊥])",
    "    11. relay took ⊥ on x and skips processing  (relay/ti[⊥])",
    "    12. relay dropped the ⊥ (pruning): nothing goes down-stream  (relay/to[⊥:pruned])",
    "    13. relay was notified  (relay/no)",
    "    14. relay notified its inputs  (relay/ni)",
    "    15. connection split.a->relay.x passed a notification back  (split.a->relay.x/no)",
    "    16. connection split.a->relay.x notified split  (split.a->relay.x/ni)",
    "  dead marking:",
    "    node camera waits for notifications from split",
    "    node split waits for notifications from join",
    "    node relay holds its lock and waits for input on split.a->relay.x",
    "    node join holds its lock and waits for input on relay.out->join.x",
    "    connection split.a->relay.x has notified split",
    "    connection split.b->join.y delivered B; it waits at join.y",
    "figure_3_17: safe       holds  (depth-first search, 82 states)",
]


def without_runs(lines: list[str]) -> list[str]:
    """The lines with the ``; ran ...`` list of methods cut from the first, after checking
    that the full search gave the trace (found it, or shortened the depth-first one's)."""
    if "; ran " not in lines[0]:
        return lines
    head, ran = lines[0].split("; ran ")
    last = ran.rsplit(", ", 1)[-1]
    assert "full search" in last and last.endswith((" s violated)", " s shortened)")), ran
    return [head + ")", *lines[1:]]


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, list[str], str]:
    code = main(["check", *argv])
    out, err = capsys.readouterr()
    return code, out.splitlines(), err


@pytest.mark.parametrize("name", ["pipeline", "hybrid", "figure_3_17"])
def test_the_examples_are_proved_deadlock_free_and_safe(
    name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, lines, err = run(capsys, str(EXAMPLES / f"{name}.py"))
    assert (code, err) == (0, "")
    assert len(lines) == 2
    assert lines[0].split(":")[1].split()[:2] == ["deadlock", "holds"]
    assert lines[1].split(":")[1].split()[:2] == ["safe", "holds"]


def test_the_examples_have_the_constructs_they_claim() -> None:
    from petriflow.graph import load_graphs

    (_, pipeline), = load_graphs(EXAMPLES / "pipeline.py")
    kinds = {(c.src.kind, c.dst.kind) for c in pipeline.connections}
    assert {("output", "input"), ("event", "slot")} <= kinds
    assert any(c.active for c in pipeline.connections)
    assert any(n.is_subgraph for n in pipeline.nodes.values())
    (_, hybrid), = load_graphs(EXAMPLES / "hybrid.py")
    kinds = {(c.src.kind, c.dst.kind) for c in hybrid.connections}
    assert {("event", "input"), ("output", "slot"), ("event", "slot")} <= kinds
    assert any(n.is_subgraph for n in hybrid.nodes.values())


def test_the_pipeline_has_no_dead_handler_outside_activity(
    capsys: pytest.CaptureFixture[str]
) -> None:
    # Activity passes once from track to follow, so only variants that need follow
    # inactive after it received a track (or a ⊥ track never sent) are dead.
    code, lines, _ = run(capsys, str(EXAMPLES / "pipeline.py"), "--property",
                         "no-dead-transitions")
    assert code == 1
    dead = lines[0].split("dead transitions ", 1)[1].split("  (")[0].split(", ")
    assert all(t.startswith(("follow/", "track.track->follow.track/")) for t in dead)
    assert "follow/ti[B+;inactive]" not in dead and "follow/ti[B;active]" not in dead


def test_figure_3_17_forced_pruning_deadlocks_with_a_trace_in_graph_terms(
    capsys: pytest.CaptureFixture[str]
) -> None:
    code, lines, err = run(capsys, FIG, "--prune", "relay")
    assert (code, err) == (1, "")
    assert without_runs(lines) == FIG_TRACE


def test_figure_3_17_reduced_and_full_search_agree(capsys: pytest.CaptureFixture[str]) -> None:
    code, lines, _ = run(capsys, FIG, "--prune", "relay", "--no-structural", "--no-por",
                         "--property", "deadlock")
    assert code == 1 and without_runs(lines) == FIG_TRACE[:-1]


def test_figure_3_17_as_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, lines, _ = run(capsys, FIG, "--prune", "relay", "--json")
    assert code == 1
    deadlock, safe = (json.loads(line) for line in lines)
    assert (deadlock["property"], deadlock["verdict"]) == ("deadlock", "violated")
    assert deadlock["trace"][10:12] == ["relay/ti[⊥]", "relay/to[⊥:pruned]"]
    assert deadlock["explained"] == [line.strip() for line in FIG_TRACE[1:17]]
    assert deadlock["final"] == [line.strip() for line in FIG_TRACE[18:24]]
    assert (safe["verdict"], safe["trace"]) == ("holds", None)


@pytest.mark.skipif(shutil.which("dot") is None, reason=NO_DOT)
def test_figure_3_17_render_trace_draws_the_dead_marking(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "dead.svg"
    code, _, err = run(capsys, FIG, "--prune", "relay", "--render-trace", str(out))
    assert code == 1 and "dead.svg" in err
    svg = out.read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    assert "join" in svg and "relay" in svg


@pytest.mark.parametrize("argv, message", [
    (["--prune", "nobody"], "pruning names node 'nobody'"),
    (["--prune", " , "], "--prune ' , ': give the ids"),
])
def test_bad_prune_requests_are_one_line_errors(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, lines, err = run(capsys, FIG, *argv)
    assert code == 2 and lines == []
    assert message in err and len(err.strip().splitlines()) == 1


def test_prune_needs_a_graph_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from petriflow.nets import Net
    from petriflow.nets.pnml import write_pnml

    path = tmp_path / "n.pnml"
    write_pnml(Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 1}), path)
    code, _, err = run(capsys, str(path), "--prune", "t")
    assert code == 2 and "--prune applies to graph files (.py)" in err


CONTRACT_DEADLOCK = '''
from petriflow import Event, Graph, Input, Node, Output, node

@node
def frames() -> int: ...

class Finder(Node):
    x = Input(int)
    a = Output(int)
    found = Event(int, triggered_by="process")  # maybe: not on every run

    def process(self, x): ...

@node
def join(x: int, y: int) -> None: ...

graph = Graph("contract", level="hfg")
finder, j = graph.add(Finder, "finder"), graph.add(join, "join")
graph.connect(graph.add(frames, "cam").out, finder.x)
graph.connect(finder.a, j.x)
graph.connect(finder.found, j.y)
'''


def test_a_contract_only_deadlock_is_warned_about_and_live_does_not_hold(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "contract.py"
    path.write_text(CONTRACT_DEADLOCK)
    code, lines, err = run(capsys, str(path), "--property", "no-dead-transitions,live,deadlock")
    assert code == 1
    # the warning is a line of the command's, not a Python warning pointing into petriflow
    warned = [line for line in err.splitlines() if "warning" in line]
    assert len(warned) == 1 and warned[0].startswith("petriflow check: warning: ")
    assert "finder.found->join.y" in warned[0] and "petriflow/" not in err
    heads = [line for line in lines if line.startswith("contract:")]
    assert heads[0].startswith("contract: no-dead-transitions holds")
    assert heads[1].startswith("contract: live       violated after ")
    assert heads[2].startswith("contract: deadlock   violated after ")
