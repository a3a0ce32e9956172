"""Model against model: does a graph behave as its FSM, or as another graph? (SEMANTICS.md 9)

Both sides become labelled transition systems: an FSM directly (:func:`fsm_lts`, one label
per transition), a graph through the reachability graph of its colour-level net, where an
*observation* names the firings an observer sees.  The LTSs are then compared with an
equivalence of :mod:`petriflow.check.equivalence` (branching bisimulation by default).

This package sits above :mod:`petriflow.graph`, :mod:`petriflow.compile` and
:mod:`petriflow.check` because it needs all three (an FSM, its compiled AFG, the
equivalences), which none of them may import together.  Its modules: ``_observe`` (what an
observer sees: observations, the LTSs of an FSM and of a graph's net), ``_explore`` (one side
of a comparison explored, reduced, decided and told back in graph terms), ``_fsm`` (graph
against its FSM, with the activity invariant), ``_graphs`` (graph against graph, and the
mapping file).

**FSM equivalence** (:func:`check_fsm_equivalence`).  Against an AFG, label ``δ`` is observed
when the firing puts the activity token (a ``+1`` token) onto the connection of ``δ``: the
emission is the moment the state is left, so between it and the target's slot the token is
"in transit into the target's node".  A firing that puts ``+1`` onto several mapped
connections at once is observed as their labels joined by ``" & "``, a step no FSM makes.
When the LTSs are equivalent, every reachable pair (marking, FSM state) of their product is
checked: exactly one holder of activity, and it is the node of the current state, or a
``+1`` token on a connection into that node, or an init port whose connections all lead
into it.  Against the SDF+ or HFG graph the FSM belongs to, label ``δ`` is the FSM's own
firing ``F/delta[δ]``.

**Observations** of :func:`check_equivalent`, one string each (the mapping file format of
``petriflow equiv`` uses the same strings):

``fsm:F.t``
    FSM ``F`` takes transition ``t``;
``enter:F.s``
    FSM ``F`` enters state ``s`` (a transition into ``s``, or its start);
``activate:k``
    node ``k`` becomes active;
``activity:C``
    a ``+1`` token is put onto connection ``C``;
``message:C``
    connection ``C`` takes a message (not ``⊥``);
``transition:NAME``
    the net transition ``NAME``, or every colour variant of the logical name ``NAME``.

A violated answer's ``details`` hold the distinguishing trace in both models' terms; its
``trace`` is the graph's firing sequence (:class:`~petriflow.check.Trace`).
"""

from petriflow.equiv._explore import EQUIVALENCES
from petriflow.equiv._fsm import check_fsm_equivalence
from petriflow.equiv._graphs import Observation, check_equivalent, load_mapping
from petriflow.equiv._observe import fsm_lts, observe

__all__ = [
    "EQUIVALENCES",
    "Observation",
    "check_equivalent",
    "check_fsm_equivalence",
    "fsm_lts",
    "load_mapping",
    "observe",
]
