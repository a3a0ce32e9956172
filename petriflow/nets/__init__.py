"""Petri nets: the frozen :class:`Net` value, its builder, markings and the token game.

Everything else in petriflow stands on this package: the compiler produces a :class:`Net`,
the checker explores it, the runtime plays its token game, and the exporters and the
renderer write it out.  It knows nothing of dataflow graphs.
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

__all__ = [
    "Arc",
    "Marking",
    "Net",
    "NetBuilder",
    "Place",
    "Transition",
    "enabled",
    "enabled_bits",
    "fire",
    "fire_bits",
    "fire_sequence",
    "from_bits",
    "incidence_matrix",
    "is_enabled",
    "to_bits",
]
