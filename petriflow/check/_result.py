"""Answers of the checker: three-valued verdicts with their witness and statistics.

No property is ever reported as holding from a partial exploration: a run that hits a
budget answers :attr:`Verdict.INCONCLUSIVE` with the numbers it reached.
"""

from __future__ import annotations

import builtins
import enum
from dataclasses import dataclass, field

from petriflow.nets import Marking, Net

__all__ = ["Result", "Run", "Stats", "Trace", "Verdict"]


class Verdict(enum.Enum):
    """The answer to one property."""

    HOLDS = "holds"
    VIOLATED = "violated"
    INCONCLUSIVE = "inconclusive"

    def __repr__(self) -> str:
        return f"Verdict.{self.name}"


@dataclass(frozen=True, slots=True)
class Trace:
    """A firing sequence from the initial marking of ``net`` (transition indices).

    ``final`` is the marking the sequence reaches.
    """

    net: Net = field(repr=False)
    transitions: tuple[int, ...]
    final: Marking

    @property
    def names(self) -> tuple[str, ...]:
        """The transition names, in firing order."""
        return tuple(self.net.transitions[t].name for t in self.transitions)

    def __len__(self) -> int:
        return len(self.transitions)


@dataclass(frozen=True, slots=True)
class Stats:
    """What a check cost and how it decided.

    ``method`` says how the answer was reached: ``"explicit"`` (full breadth-first
    exploration), ``"explicit+por"`` (stubborn-set reduced exploration), ``"dfs"`` or
    ``"dfs+por"`` (depth-first search, in full or along stubborn sets), ``"symbolic"``
    (every marking at once as a BDD, :mod:`petriflow.check.symbolic`), or
    ``"structural:<proof>"`` (``siphon-trap``, ``state-equation``, ``invariant``) for
    proofs that explore nothing.
    ``stopped`` is true when the search ended before it had expanded every state it found
    (at a witness, or a budget): ``states`` and ``edges`` then count what it explored up to
    that point, not the whole state space.
    """

    states: int = 0
    edges: int = 0
    seconds: float = 0.0
    peak_bytes: int = 0
    method: str = "explicit"
    stopped: bool = False


@dataclass(frozen=True, slots=True)
class Run:
    """One method's part in a check: which it was, how long it ran, what it concluded.

    ``outcome`` is ``"holds"`` or ``"violated"`` (it decided), ``"shortened"`` (a
    breadth-first search replaced a violation's trace by a shortest one), ``"no proof"``
    (a structural test that does not apply or found no proof), ``"stopped"`` (another
    method decided first, or the budget ran out) or ``"inconclusive"``.  A check run on
    a reduced net (:mod:`petriflow.check.reductions`) starts with method ``"reduce"``,
    whose outcome says how much it removed (``"320->146 places 248->100 transitions"``).

    >>> Run("dfs", 0.25, "violated", states=1200)
    Run(method='dfs', seconds=0.25, outcome='violated', states=1200)
    """

    method: str
    seconds: float
    outcome: str
    states: int = 0


@dataclass(frozen=True, slots=True)
class Result:
    """The answer to one property of one net.

    ``trace`` is the shortest witness when ``verdict`` is ``VIOLATED`` (``None`` for
    structural refutations that have none); ``reason`` says which budget ran out when it is
    ``INCONCLUSIVE``, or what a structural proof showed.

    ``runs`` lists the methods a check ran under its one budget, in the order they
    started, with their times (empty when one method alone was asked for); ``stats.method``
    names the one that decided.  ``shortest`` says whether a violation's trace is a
    shortest one (``None`` where there is no trace).  A check decided on a reduced net
    says so in ``details["reduction"]`` (places and transitions before and after, what
    each rule removed); its ``stats`` then count the reduced net's states, and its trace
    is one of the original net.
    """

    property: str
    verdict: Verdict
    stats: Stats = field(default_factory=Stats)
    trace: Trace | None = None
    reason: str | None = None
    details: dict[str, object] = field(default_factory=dict)
    runs: tuple[Run, ...] = ()
    shortest: bool | None = None

    @builtins.property
    def holds(self) -> bool:
        """Whether the property was proved."""
        return self.verdict is Verdict.HOLDS

    @builtins.property
    def violated(self) -> bool:
        """Whether the property was refuted."""
        return self.verdict is Verdict.VIOLATED

    @builtins.property
    def inconclusive(self) -> bool:
        """Whether a budget ran out before an answer."""
        return self.verdict is Verdict.INCONCLUSIVE

    def _repr_html_(self) -> str:
        """A notebook shows the verdict and, for a violation, the trace and the final
        marking in graph terms with their drawing (a note instead without Graphviz)."""
        from petriflow._display import result_html

        return result_html(self)
