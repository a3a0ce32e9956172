"""What a node promised: its contract checked on every run of a handler.

A handler's return value must have the shape of the node's outputs, each message the type
and ``emits`` of its output, each event a handler triggers one its contract lets it trigger
(of the declared type, ``always`` events exactly once, one member of an exclusive group at
most).  Each check raises :class:`~petriflow.errors.ContractError` naming the node, the port
and the rule.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from petriflow.errors import ContractError
from petriflow.graph import Output, conforms, type_name
from petriflow.runtime._handlers import Job, Live
from petriflow.runtime._plan import PlanNode
from petriflow.runtime._text import describe, describe_error

__all__ = ["check_trigger", "check_type", "closing", "gate_closed", "outputs"]


def _returned(k: str, data: tuple[Output, ...], result: Any,
              published: Mapping[str, Any] | None) -> dict[str, Any]:
    """``{output: message}`` from what ``process`` returned or published; a value of the
    wrong shape, or naming an output the node does not have, breaks its contract."""
    names = [o.name for o in data]
    if published:
        if result is not None:
            raise ContractError(f"node {k!r} both published outputs and returned "
                                f"{describe(result)}; do one or the other", node=k,
                                port=next(iter(published)))
        return dict(published)
    if not data:
        if result is not None:
            raise ContractError(f"node {k!r} returned {describe(result)} but declares no "
                                f"outputs", node=k)
        return {}
    if len(data) == 1:
        return {names[0]: result}
    if result is None:
        return {}
    if isinstance(result, Mapping):
        outputs = dict(result)
        wrong = next((key for key in outputs if not isinstance(key, str) or key not in names),
                     None)
        if wrong is not None:
            raise ContractError(f"node {k!r} returned a message for output {describe(wrong)}, "
                                f"which it does not have; its outputs are: {', '.join(names)}",
                                node=k, port=wrong if isinstance(wrong, str) else describe(wrong))
        return outputs
    if isinstance(result, tuple) and len(result) == len(data):
        return dict(zip(names, result, strict=True))
    shape = f"a tuple of {len(result)}" if isinstance(result, tuple) else \
        f"{describe(result)} ({type(result).__name__})"
    raise ContractError(f"node {k!r} returned {shape}; with outputs {', '.join(names)} return "
                        f"a tuple of {len(data)}, a dict of some of them, or None", node=k)


def _check_emits(k: str, output: Output, value: Any) -> None:
    if value is None and output.emits == "always":
        raise ContractError(f"node {k!r} sent no message on output {output.name!r}, which its "
                            f"contract declares emits='always'", node=k, port=output.name)
    if value is not None and output.emits == "never":
        raise ContractError(f"node {k!r} sent {describe(value)} on output {output.name!r}, "
                            f"which its contract declares emits='never'", node=k,
                            port=output.name)


def _check_output(k: str, output: Output, value: Any) -> None:
    """The message ``value`` (``None``: ``⊥``) of ``output`` against its ``emits`` and type."""
    if value is None or output.emits == "never":
        _check_emits(k, output, value)
    if value is not None and type(value) is not output.type:  # exactly its class: fits
        check_type(k, "output", output.name, output.type, value)


def check_type(k: str, kind: str, port: str, tp: Any, value: Any) -> None:
    """A message must be of its port's declared type; ``None`` is ``⊥`` (or an event
    without a value) and always fits."""
    if value is None:
        return
    try:
        fits = conforms(value, tp)
    except Exception:  # a value whose class lookup raises fits no type
        fits = False
    if not fits:
        raise ContractError(f"node {k!r} sent {describe(value)} ({type(value).__name__}) on "
                            f"{kind} {port!r}, which is declared {type_name(tp)}", node=k,
                            port=port)


def gate_closed(pn: PlanNode, act: int) -> bool:
    """Whether ``pn`` is an activity gate that is inactive (it forwards only ``⊥``)."""
    return (pn.spec is not None and pn.spec.activity == "gate" and pn.activity is not None
            and act == pn.activity[1])


def closing(live: Live, job: Job) -> list[str]:
    """Check the run's ``always`` events; the exclusive groups it triggered no member
    of (their ``none`` choice is owed to the net before the run ends)."""
    spec = live.plan.spec
    if spec is None:
        return []
    may = live.may.get(job.handler)
    if may is None:
        may = live.may[job.handler] = tuple(e for e in spec.events
                                            if job.handler in spec.triggers(e))
    if not may:
        return []
    triggered = {e for e, _ in job.events}
    missing = next((e.name for e in may if e.always and e.name not in triggered), None)
    if missing is not None:
        raise ContractError(f"node {live.plan.id!r}: {job.handler} returned without "
                            f"triggering event {missing!r}, which its contract declares "
                            f"always=True", node=live.plan.id, port=missing)
    used = {e.group for e in may if e.name in triggered}
    return [g for g in dict.fromkeys(e.group for e in may if e.group is not None)
            if g not in used]


def outputs(live: Live, job: Job) -> dict[str, Any]:
    """The message (or ``None`` for ``⊥``) of every output, checked against the
    contract."""
    pn = live.plan
    if pn.spec is None:
        port = pn.port
        return {port.name: job.result} if port is not None and port.kind == "*O" else {}
    data = live.data_outputs
    if len(data) == 1 and not job.published and not live.param_outputs:
        # the common shape, one output and nothing published: no mapping to read
        _check_output(pn.id, data[0], job.result)
        return {data[0].name: job.result}
    try:
        outputs = _returned(pn.id, data, job.result, job.published)
    except ContractError:
        raise
    except Exception as error:  # the returned object's own methods raised while read
        raise ContractError(f"node {pn.id!r}: process returned {describe(job.result)}, "
                            f"which raised {describe_error(error)} when read as its "
                            f"outputs {', '.join(o.name for o in data)}",
                            node=pn.id) from error
    for o in data:
        _check_output(pn.id, o, outputs.get(o.name))
    for out_port, name in live.param_outputs:
        outputs[out_port] = live.obj.params.get(name) if live.obj is not None else None
    return outputs


def check_trigger(live: Live, event: str, value: Any) -> None:
    pn, job = live.plan, live.job
    k, spec = pn.id, pn.spec
    events = ", ".join(e.name for e in spec.events) if spec else ""
    if not isinstance(event, str):
        raise ContractError(f"node {k!r} triggered {describe(event)}, which is no event "
                            f"name; its events are: {events or 'none'}", node=k,
                            port=describe(event))
    decl = spec.port(event) if spec is not None else None
    if spec is None or decl is None or decl.kind != "event":
        raise ContractError(f"node {k!r} has no event {event!r}; its events are: "
                            f"{events or 'none'}", node=k, port=event)
    if job is None or not job.running:
        raise ContractError(f"node {k!r} triggered event {event!r} outside its handlers; "
                            f"trigger events from process or a slot", node=k, port=event)
    allowed = spec.triggers(decl)  # type: ignore[arg-type]
    if job.handler not in allowed:
        raise ContractError(f"node {k!r}: {job.handler} triggered event {event!r}, which "
                            f"its contract lets only {', '.join(allowed) or 'no handler'} "
                            f"trigger", node=k, port=event)
    group = getattr(decl, "group", None)
    if group is not None:
        other = next((e for e, _ in job.events
                      if getattr(spec.port(e), "group", None) == group), None)
        if other is not None:
            raise ContractError(f"node {k!r}: {job.handler} triggered event {event!r} "
                                f"after {other!r} in the same run; its contract makes "
                                f"group {group!r} mutually exclusive (at most one, "
                                f"once)", node=k, port=event)
    if getattr(decl, "always", False) and any(e == event for e, _ in job.events):
        raise ContractError(f"node {k!r}: {job.handler} triggered event {event!r} twice "
                            f"in one run; its contract (always=True) says exactly once",
                            node=k, port=event)
    check_type(k, "event", event, decl.type, value)
