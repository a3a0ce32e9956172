"""Petri nets: the frozen :class:`Net` value, its builder, markings and the token game.

Everything else in petriflow stands on this package: the compiler produces a :class:`Net`,
the checker explores it, the runtime plays its token game, and the exporters and the
renderer write it out.  It knows nothing of dataflow graphs beyond the origin a compiled
place or transition carries (the graph element, its role), which
:mod:`petriflow.nets.origin` reads in graph terms.
"""

from petriflow.nets._firing import (
    enabled,
    enabled_bits,
    fire,
    fire_bits,
    fire_sequence,
    from_bits,
    incidence_matrix,
    is_enabled,
    to_bits,
)
from petriflow.nets._net import Arc, Marking, Net, NetBuilder, Place, Transition
from petriflow.nets._replay import fire_prefix
from petriflow.nets.pnml import parse_pnml, read_pnml, to_pnml, write_pnml
from petriflow.nets.promela import (
    SpinResult,
    promela_identifier,
    run_spin,
    to_promela,
    write_promela,
)
from petriflow.nets.structure import (
    StructuralFacts,
    is_extended_free_choice,
    is_free_choice,
    is_marked_graph,
    is_ordinary,
    is_pure,
    is_state_machine,
    structural_facts,
)

__all__ = [
    "Arc",
    "Marking",
    "Net",
    "NetBuilder",
    "Place",
    "SpinResult",
    "StructuralFacts",
    "Transition",
    "enabled",
    "enabled_bits",
    "fire",
    "fire_bits",
    "fire_prefix",
    "fire_sequence",
    "from_bits",
    "incidence_matrix",
    "is_enabled",
    "is_extended_free_choice",
    "is_free_choice",
    "is_marked_graph",
    "is_ordinary",
    "is_pure",
    "is_state_machine",
    "parse_pnml",
    "promela_identifier",
    "read_pnml",
    "run_spin",
    "structural_facts",
    "to_bits",
    "to_pnml",
    "to_promela",
    "write_pnml",
    "write_promela",
]
