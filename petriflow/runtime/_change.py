"""Live changes: carrying a running graph's marking over to the net of the changed graph
(dissertation section 9.2; :meth:`petriflow.runtime.Runtime.change`)."""

from __future__ import annotations

from typing import Any

from petriflow.compile import pipelined_connections
from petriflow.errors import RunError
from petriflow.nets import Net
from petriflow.runtime._plan import BOTTOM, split_connection

__all__ = ["carry"]


def carry(old: Net, marks: list[int], old_vals: list[Any], new: Net,
          ) -> tuple[list[int], list[Any]]:
    """The marking and messages of ``new`` that continue ``marks`` and ``old_vals`` of
    ``old`` (see :meth:`Runtime.change`); a change that cannot be carried over raises
    ``RunError``."""
    carried = list(new.initial)
    vals: list[Any] = [None] * (len(new.places) + 1)
    for i, place in enumerate(new.places):
        j = old.place_index.get(place.name)
        if j is not None:
            carried[i], vals[i] = marks[j], old_vals[j]
    elements = {p.element for p in new.places}
    for j, place in enumerate(old.places):
        if not marks[j] or place.name in new.place_index or place.element not in elements:
            continue
        if place.role == "notify" and f"{place.element}/enabled" in new.place_index:
            # the node became a source: being notified is being enabled again
            carried[new.place_index[f"{place.element}/enabled"]] = 1
            continue
        raise RunError(f"place {place.name!r} holds a token but the changed graph's net "
                       f"has no such place; change the graph when {place.element!r} "
                       f"is idle", node=place.element)
    olds = {p.element for p in old.places if p.role == "enabled"}
    for conn in sorted({p.element for p in new.places if p.role == "enabled"
                        and p.element and "->" in p.element} - olds):
        (src, port), (dst, _) = split_connection(conn)
        owner = f"{src}.{port}" if f"{src}.{port}/sent" in new.place_index else src
        sent = new.place_index.get(f"{owner}/sent")
        if sent is not None and carried[sent]:
            bottom = new.place_index.get(f"{conn}/in[{BOTTOM}]")
            if bottom is not None:
                carried[bottom] = 1
            else:
                carried[new.place_index[f"{conn}/nout"]] = 1
        into_input = any(new.transitions[t].role == "ti" and new.transitions[t].element == dst
                         for i, p in enumerate(new.places)
                         if p.element == conn and p.role == "out" for t in new.consumers[i])
        mid = [p for p in (f"{dst}/busy[B]", f"{dst}/busy[{BOTTOM}]", f"{dst}/running",
                           f"{dst}/sent", f"{dst}/notify")
               if p in new.place_index and carried[new.place_index[p]]]
        if into_input and mid:
            raise RunError(f"connection {conn} goes into node {dst!r}, which is in the "
                           f"middle of an iteration ({mid[0]} is marked); change the graph "
                           f"when {dst!r} is idle", node=dst)
    # a target between ti and ni has notified a pipelined input already, and will
    # notify a plain one: switching would lose that notification or send it twice
    shared = {p.element for p in old.places if p.role == "nin"}
    for conn in sorted((pipelined_connections(old) ^ pipelined_connections(new)) & shared):
        (_, _), (dst, _) = split_connection(conn)
        mid = [p.name for j, p in enumerate(old.places) if marks[j] and p.element == dst
               and p.role in ("busy", "running", "sent", "notify")]
        if mid:
            raise RunError(f"connection {conn} changes whether it is pipelined while "
                           f"node {dst!r} is in the middle of an iteration ({mid[0]} is "
                           f"marked), so its notification would be lost or sent twice; "
                           f"change the graph when {dst!r} is idle", node=dst)
    return carried, vals
