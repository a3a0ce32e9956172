"""Graph -> Petri net: nodes, connections, slots and events, relays, FSMs, colours.

:func:`compile_graph` gives exactly the places and transitions of SEMANTICS.md, each
carrying its ``name``, ``role`` (the part after ``/`` without the ``[...]`` suffix) and the
graph ``element`` it comes from: a node id ``k``, a connection id ``src.port->dst.port``,
or ``k.e``/``k.s`` for the parts of event ``e`` and slot ``s`` of ``k``.
:func:`analyse_pruning` is the execution-pruning analysis the colour level uses.

Names beyond those SEMANTICS.md lists (all stable):

- only connected ports exist for the net: an unconnected output, event, slot or optional
  input has no places, and ``k/ti`` reads ``k.e/enabled`` of connected events only;
- nodes of a sub-graph node ``v`` are ``v:k``, its inner connections ``v:a.x->v:*y``;
  ``v`` itself is a relay with ``v/enabled``, ``v/running``, ``v/sent``, ``v/notify`` and
  ``v/ti``, ``v/to``, ``v/no``, ``v/ni``; an iterating one adds ``v/element``,
  ``v/gathered`` and ``v/next``, ``v/gather``, ``v/resume``; a slot or event ``p`` of ``v``
  relays through ``v.p/enabled``, ``v.p/busy[c]``, ``v.p/fire[c]``, ``v.p/done[c]``;
- a port ``x`` of the top-level graph is the environment, element ``*x``: ``*O`` a source
  node, ``*I`` a sink, ``*S`` a slot-only node (``*x.x/fire[c]``), ``*E`` an event with
  ``*x/enabled``, ``*x/sent``, ``*x/fire``, ``*x/notified`` (an ``init`` port is never
  re-enabled, so it fires once);
- an FSM ``F`` (element ``F``) has ``F/state[s]`` (role ``state``, or ``final`` for states
  of ``F``: a marking holding a ``final`` place is terminal, not a deadlock),
  ``F/delta[t]`` per transition, ``F/ignore[s:c]`` for an event ``c`` that state ``s`` does
  not wait for, and, when the initial state emits on entry, ``F/start`` and
  ``F/enter[s0]``; it listens on connections ``k.e->F.k_e`` and emits through the event
  parts ``F.k_s`` (connections ``F.k_s->k.s``).

- a node contract (SEMANTICS.md section 7) adds, per handler run ``h`` (``process`` or
  ``s[c]``): for an ``always`` event ``e`` places ``k.e/due[h]`` (made by the run's start,
  taken by ``k.e/fire[h]``) and ``k.e/paid[h]`` (made by that fire, taken by the run's
  ``to``/``done``), so the event fires exactly once per run; for an exclusive group ``g``
  places ``k.g/open[h]``, ``k.g/closed[h]`` (element ``k.g``) and the transition
  ``k.g/none[h]`` (role ``none``: the run triggers no member), so a run's end needs exactly
  one of "a member fired" or "none";
- a pipelined connection ``c`` into an input of ``k`` (SEMANTICS.md section 11) gets its
  ``c/nin`` from ``k/ti`` (every colour variant) instead of ``k/ni``; a node none of whose
  inputs is left unpipelined has no ``k/notify`` and no ``k/ni``, and its ``k/no``
  produces only ``k/enabled``, as a source's does.  For a sub-graph node ``v``, ``v/ti``
  notifies its pipelined outer inputs and ``v/to`` its pipelined inner connections into
  ``*I``; ``v/ni`` (which re-enables ``v``) and ``v/no`` leave those out.  Connections into
  slots and FSMs are never pipelined;
- an iterating sub-graph node ``v`` at the colour level: ``v/next`` puts a message on the
  inner connections, ``v/gather[binding]`` takes whatever colours the inner graph answers,
  and ``v/to`` always sends a message (the gathered list, maybe empty).

Every place and transition carries its origin as data: ``element``, ``role``, the
bracketed ``arg`` and the ``colour``.  :func:`describe` reads a compiled transition's
origin as a :class:`Term` (node, port, handler run, connection), :func:`connection_ends`
splits a connection id, and :func:`pipelined_connections` names the pipelined connections
of a net (all three from :mod:`petriflow.nets.origin`, below the checker too, whose trace
explainer reads the same terms), so that no caller parses names.

Colour level: place variants are ``p[B]``, ``p[⊥]``, ``p[B+]``, ``p[B-]``, ``p[E]``,
``p[E+]``, ``p[E-]`` and ``k/busy[B]`` (``fk`` runs) or ``k/busy[⊥]`` (skipped).  A
transition variant is ``t[binding]``: for ``k/ti`` the colours taken, input by input; for
``k/to`` ``busy:emitted`` (one colour per connected output), or ``⊥:pruned`` when the
``⊥`` is dropped; each followed by ``;active``/``;inactive`` where activity matters.  A
node that ``forwards_activity`` remembers the modifier its run received in ``k/busy[B+]``,
``k/busy[B-]`` (or ``k/busy[B]`` for 0) and emits it: ``k/to[B+:B;active]``, and its
events fired by ``process`` are ``k.e/fire[process][B+;active]``.
"""

from petriflow.compile._compiler import compile_graph
from petriflow.compile._fsm_afg import FsmMapping, fsm_afg_mapping, fsm_to_afg
from petriflow.compile._pruning import PruningInfo, analyse_pruning
from petriflow.nets.origin import Term, connection_ends, describe, pipelined_connections

__all__ = ["FsmMapping", "PruningInfo", "Term", "analyse_pruning", "compile_graph",
           "connection_ends", "describe", "fsm_afg_mapping", "fsm_to_afg",
           "pipelined_connections"]
