"""One viewed graph file: its graph (or mission), its compiled net, the proof being
stepped through and the live run."""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from petriflow.errors import CheckError, GraphFileError, PetriflowError
from petriflow.graph import Graph, load_graph_file
from petriflow.nets import Marking, Net
from petriflow.view._live import LiveRun, world_shapes
from petriflow.view._state import describe_graph, marking_view, read_check_json, step_markings

if TYPE_CHECKING:
    from petriflow.robots import Mission, SimLink

__all__ = ["PROPERTIES", "Proof", "Session"]

#: The properties the page can check.
PROPERTIES = ("deadlock", "safe")


@dataclass(frozen=True)
class Proof:
    """A violation to step through: its net, trace and the marking after each step."""

    property: str
    verdict: str
    how: str
    net: Net
    names: tuple[str, ...]
    explained: tuple[str, ...]
    final: tuple[str, ...]
    markings: tuple[Marking, ...]
    prune: tuple[str, ...]

    def view(self) -> dict[str, Any]:
        """The proof as the page steps through it (JSON-ready)."""
        return {"property": self.property, "verdict": self.verdict, "how": self.how,
                "names": list(self.names), "explained": list(self.explained),
                "final": list(self.final), "prune": list(self.prune),
                "steps": [marking_view(self.net, m) for m in self.markings]}


class Session:
    """What the server shows of graph file ``path`` (its graph ``name`` when it has
    several); ``prune`` are the nodes the proof view forces pruning on by default.

    Raises :class:`~petriflow.errors.GraphFileError` for a file that holds no graph, and
    :class:`~petriflow.errors.PetriflowError` for an unknown graph name.
    """

    def __init__(self, path: str | Path, name: str | None = None,
                 prune: Sequence[str] = ()) -> None:
        from petriflow.robots import find_mission

        self.path = str(path)
        if Path(self.path).suffix.lower() != ".py":
            raise GraphFileError(f"cannot view {self.path!r}: it is no graph file (.py); "
                                 f"petriflow view shows the graphs a Python file defines",
                                 file=self.path)
        loaded = load_graph_file(self.path)
        self.mission: Mission | None = find_mission(loaded.namespace, self.path)
        self.log: list[str] = []
        link: SimLink | None = None
        graph: Graph | None = None
        if self.mission is not None:
            # as petriflow run: the mission, unless --graph names another of the file's graphs
            graph, link = self.mission.start(echo=self.log.append)
            if name is not None and name != graph.name:
                self.mission, graph, link = None, None, None
        if graph is None:
            graph = loaded.graph(name)
        self.graph = graph
        self.world = None if link is None else world_shapes(link)
        self.prune = tuple(prune)
        self.proof: Proof | None = None
        self._proof_lock = threading.Lock()
        self.live = LiveRun(self._make)

    def _make(self) -> tuple[Graph, SimLink | None]:
        if self.mission is None:
            return self.graph, None
        self.log.clear()
        return self.mission.start(echo=self.log.append)

    def net(self, prune: Sequence[str] = ()) -> Net:
        """The colour-level net the graph compiles to, pruning forced on ``prune``."""
        from petriflow.compile import compile_graph

        forced = dict.fromkeys(prune, True)
        return compile_graph(self.graph, colours=True, pruning=forced or True)

    def model(self) -> dict[str, Any]:
        """The graph as the page shows it, with the running graph's parameter values."""
        described = describe_graph(self.graph, self.live.params() or None)
        return {**described, "file": self.path, "mission": self.mission is not None,
                "world": self.world, "prune": list(self.prune),
                "properties": list(PROPERTIES)}

    def check(self, prop: str, prune: Sequence[str], timeout: float) -> dict[str, Any]:
        """Check ``prop`` on the net (pruning forced on ``prune``) within ``timeout``
        seconds; a violation becomes the :attr:`proof` to step through."""
        from petriflow.check import check_deadlock, check_safe
        from petriflow.check._traces import explain_marking, explain_trace

        if prop not in PROPERTIES:
            raise CheckError(f"property {prop!r} is unknown to the view; choose from: "
                             f"{', '.join(PROPERTIES)}")
        if not 0 < timeout <= 600:
            raise CheckError(f"timeout {timeout!r} s: give a number of seconds in (0, 600]")
        net = self.net(prune)
        checker = check_deadlock if prop == "deadlock" else check_safe
        result = checker(net, progress=False, timeout=timeout)
        answer: dict[str, Any] = {"property": prop, "verdict": result.verdict.value,
                                  "how": result.stats.method, "states": result.stats.states,
                                  "reason": result.reason, "proof": None}
        if result.trace is not None:
            proof = Proof(prop, result.verdict.value, result.stats.method, net,
                          result.trace.names, tuple(explain_trace(result.trace)),
                          tuple(explain_marking(net, result.trace.final)),
                          tuple(step_markings(net, result.trace.transitions)), tuple(prune))
            with self._proof_lock:
                self.proof = proof
            answer["proof"] = proof.view()
        return answer

    def open_result(self, text: str) -> dict[str, Any]:
        """Step through the trace of a ``petriflow check --json`` output ``text``."""
        from petriflow.check._traces import explain_marking

        record = read_check_json(text)
        prune = tuple(record["prune"])
        net = self.net(prune)
        try:
            markings = step_markings(net, record["trace"])
        except PetriflowError as error:
            raise CheckError(f"the check result's trace does not run on graph "
                             f"{self.graph.name!r} of {self.path!r}: {error}; was it checked "
                             f"from another file?") from None
        explained = record.get("explained")
        proof = Proof(str(record.get("property")), "violated", str(record.get("how", "")),
                      net, tuple(record["trace"]),
                      tuple(explained) if isinstance(explained, list) else tuple(record["trace"]),
                      tuple(explain_marking(net, markings[-1])), tuple(markings), prune)
        with self._proof_lock:
            self.proof = proof
        return {"property": proof.property, "verdict": "violated", "how": proof.how,
                "states": None, "reason": None, "proof": proof.view()}

    def proof_marking(self, step: int) -> tuple[Net, Marking]:
        """The net and the marking after ``step`` firings of the current proof."""
        proof = self.proof
        if proof is None:
            raise CheckError("there is no trace to step through: check a property that is "
                             "violated, or open a petriflow check --json result")
        if not 0 <= step < len(proof.markings):
            raise CheckError(f"step {step} is outside the trace; give 0..{len(proof.markings) - 1}")
        return proof.net, proof.markings[step]

    def close(self) -> None:
        """Stop the live run."""
        self.live.close()
