"""The model checker: explore nets, decide properties, explain the answers.

Every answer is a :class:`Result` with a three-valued :class:`Verdict`; a violated property
carries a witness :class:`Trace` (:attr:`Result.shortest` says whether it is a shortest
one), and :attr:`Result.runs` lists the methods a check ran (:class:`Run`).  The
equivalence checks and labelled transition systems (and scipy behind them), and the
structural proofs (and z3 behind them), are imported when first used, so that a check
that a search decides does not pay for them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from petriflow.check._explore import ReachabilityGraph, StateSpace, explore, reachability_graph
from petriflow.check._result import Result, Run, Stats, Trace, Verdict
from petriflow.check._stubborn import find_deadlock_por
from petriflow.check._traces import explain_marking, explain_trace
from petriflow.check.properties import (
    PlaceInvariant,
    at_most_one,
    check_bounded,
    check_deadlock,
    check_home_marking,
    check_invariant,
    check_live,
    check_reversible,
    check_safe,
    exactly_one,
    find_dead_transitions,
    never_both,
)

if TYPE_CHECKING:
    from petriflow.check._linear import (
        find_bounding_invariants,
        find_unsafe_candidates,
        prove_deadlock_free_by_state_equation,
    )
    from petriflow.check._reduce import REDUCED, reduced_graph
    from petriflow.check.equivalence import (
        Diamond,
        Formula,
        Negation,
        branching_bisimilar,
        trace_equivalent,
        weakly_bisimilar,
    )
    from petriflow.check.lts import LTS, TAU, lts_from_net, tau_reduce
    from petriflow.check.reductions import Reduction, reduce_net
    from petriflow.check.structural import (
        check_unreachable,
        find_siphon_without_marked_trap,
        has_siphon_trap_property,
        is_unreachable_by_state_equation,
        place_invariants,
        prove_deadlock_free,
        prove_live,
        prove_safe,
        transition_invariants,
    )
    from petriflow.check.symbolic import SymbolicSpace, symbolic_explore

#: Where each lazily imported public name lives.
_LAZY = {
    **dict.fromkeys(("REDUCED", "reduced_graph"), "petriflow.check._reduce"),
    **dict.fromkeys(("Diamond", "Formula", "Negation", "branching_bisimilar",
                     "trace_equivalent", "weakly_bisimilar"), "petriflow.check.equivalence"),
    **dict.fromkeys(("LTS", "TAU", "lts_from_net", "tau_reduce"), "petriflow.check.lts"),
    **dict.fromkeys(("Reduction", "reduce_net"), "petriflow.check.reductions"),
    **dict.fromkeys(("SymbolicSpace", "symbolic_explore"), "petriflow.check.symbolic"),
    **dict.fromkeys(("find_bounding_invariants", "find_unsafe_candidates",
                     "prove_deadlock_free_by_state_equation"), "petriflow.check._linear"),
    **dict.fromkeys(("check_unreachable", "find_siphon_without_marked_trap",
                     "has_siphon_trap_property", "is_unreachable_by_state_equation",
                     "place_invariants", "prove_deadlock_free", "prove_live", "prove_safe",
                     "transition_invariants"), "petriflow.check.structural"),
}


def __getattr__(name: str) -> object:
    home = _LAZY.get(name)
    if home is None:
        raise AttributeError(f"module 'petriflow.check' has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "LTS",
    "REDUCED",
    "TAU",
    "Diamond",
    "Formula",
    "Negation",
    "PlaceInvariant",
    "ReachabilityGraph",
    "Reduction",
    "Result",
    "Run",
    "StateSpace",
    "Stats",
    "SymbolicSpace",
    "Trace",
    "Verdict",
    "at_most_one",
    "branching_bisimilar",
    "check_bounded",
    "check_deadlock",
    "check_home_marking",
    "check_invariant",
    "check_live",
    "check_reversible",
    "check_safe",
    "check_unreachable",
    "exactly_one",
    "explain_marking",
    "explain_trace",
    "explore",
    "find_bounding_invariants",
    "find_dead_transitions",
    "find_deadlock_por",
    "find_siphon_without_marked_trap",
    "find_unsafe_candidates",
    "has_siphon_trap_property",
    "is_unreachable_by_state_equation",
    "lts_from_net",
    "never_both",
    "place_invariants",
    "prove_deadlock_free",
    "prove_deadlock_free_by_state_equation",
    "prove_live",
    "prove_safe",
    "reachability_graph",
    "reduce_net",
    "reduced_graph",
    "symbolic_explore",
    "tau_reduce",
    "trace_equivalent",
    "transition_invariants",
    "weakly_bisimilar",
]
