"""Does a graph behave as another graph, each seen through its observations?

:func:`check_equivalent` compares two graphs under a mapping ``{label: (observations in a,
observations in b)}``; :func:`load_mapping` reads that mapping from the JSON or TOML file of
``petriflow equiv``.
"""

from __future__ import annotations

import json
import time
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path

from petriflow.check import TAU, Result, Verdict
from petriflow.equiv._explore import (
    EQUIVALENCES,
    Equivalence,
    _decide,
    _equivalence,
    _explore,
    _graph_lines,
    _stats,
)
from petriflow.equiv._observe import JOIN
from petriflow.errors import CheckError
from petriflow.graph import Graph

__all__ = ["Observation", "check_equivalent", "load_mapping"]

#: label -> (observations in model a, observations in model b)
Observation = Mapping[str, tuple[str | Sequence[str], str | Sequence[str]]]


def _specs(mapping: Observation) -> tuple[dict[str, list[str]], dict[str, list[str]]]:
    if not isinstance(mapping, Mapping) or not mapping:
        raise CheckError("the mapping must give at least one label: {label: (observations in "
                         "a, observations in b)}")
    a: dict[str, list[str]] = {}
    b: dict[str, list[str]] = {}
    for label, pair in mapping.items():
        if not isinstance(label, str) or not label or label == TAU or JOIN in label:
            raise CheckError(f"label {label!r} must be a non-empty string, not {TAU!r}, "
                             f"without {JOIN!r}")
        if not isinstance(pair, tuple | list) or len(pair) != 2:
            raise CheckError(f"label {label!r}: give (observations in a, observations in b); "
                             f"got {pair!r}")
        for out, given, side in ((a, pair[0], "a"), (b, pair[1], "b")):
            group = [given] if isinstance(given, str) else list(given)
            if not group or not all(isinstance(x, str) for x in group):
                raise CheckError(f"label {label!r}: the observations in {side} must be one "
                                 f"string or a list of strings; got {given!r}")
            out[label] = group
    return a, b


def check_equivalent(graph_a: Graph, graph_b: Graph, mapping: Observation, *,
                     equivalence: Equivalence = "branching", max_states: int | None = None,
                     timeout: float | None = None, reduce: bool = True) -> Result:
    """Whether two graphs behave alike, each seen through its observations of ``mapping``.

    Parameters
    ----------
    graph_a, graph_b
        The models (say an SDF+ graph with its FSM, and an AFG of the same robot).
    mapping
        ``{label: (observations in a, observations in b)}``; an observation is one string
        of the module documentation or a list of them (any of them is the label).
        Everything not observed is internal.
    equivalence, max_states, timeout, reduce
        As for :func:`check_fsm_equivalence`.

    Returns
    -------
    Result
        ``property="equivalence"``; when violated ``details`` has ``"trace"``, ``"side"``
        (``"a"`` or ``"b"``), ``"label"``, ``"a_trace"``, ``"b_trace"`` (each model's
        firings told in graph terms, as far as it can follow the trace) and
        ``"explanation"``; ``trace`` is the firing sequence of the side that can do it all.
        With ``reduce``, ``details["reduction"]`` says per model (``"a"``, ``"b"``) what
        the reduction did (see :func:`check_fsm_equivalence`).

    Examples
    --------
    >>> from petriflow.compile import fsm_to_afg
    >>> from petriflow.graph import Graph
    >>> fsm = Graph("spec").fsm("ctl", states=["idle", "run"], initial="idle")
    >>> _ = fsm.transition("idle", "run"), fsm.transition("run", "idle")
    >>> one, two = fsm_to_afg(fsm), fsm_to_afg(fsm, name="again")
    >>> check_equivalent(one, two, {"run": ("activate:run", "activate:run")}).holds
    True
    """
    _equivalence(equivalence)  # refuse a bad name before compiling anything
    specs_a, specs_b = _specs(mapping)
    started = time.perf_counter()
    deadline = None if timeout is None else time.monotonic() + timeout
    a = _explore(graph_a, specs_a, max_states, deadline, reduce)
    details: dict[str, object] = {"equivalence": equivalence}
    if not a.space.complete:
        # the answer is inconclusive whatever b does: b is not explored
        if reduce:
            details["reduction"] = {"a": a.reduction}
        return Result("equivalence", Verdict.INCONCLUSIVE,
                      _stats(Result("equivalence", Verdict.INCONCLUSIVE), started, a),
                      reason=f"the left LTS is incomplete ({a.space.space.reason}); graph "
                             f"{graph_b.name!r} was not explored", details=details)
    b = _explore(graph_b, specs_b, max_states, deadline, reduce)
    answer = _decide(equivalence, a.lts, b.lts)
    stats = _stats(answer, started, a, b)
    if reduce:
        details["reduction"] = {"a": a.reduction, "b": b.reduction}
    if answer.inconclusive:
        return Result("equivalence", Verdict.INCONCLUSIVE, stats, reason=answer.reason,
                      details=details)
    if answer.holds:
        return Result("equivalence", Verdict.HOLDS, stats, details=details)
    labels = tuple(str(x) for x in answer.details["trace"])  # type: ignore[attr-defined]
    who = "a" if answer.details["side"] == "left" else "b"
    label = str(answer.details["label"])
    trace_a, lines_a, offers_a = _graph_lines(a, labels)
    trace_b, lines_b, offers_b = _graph_lines(b, labels)
    names = {"a": f"graph {graph_a.name!r}", "b": f"graph {graph_b.name!r}"}
    before = labels if label == TAU else labels[:-1]
    other = names["b" if who == "a" else "a"]
    doing = ("an internal step that changes what it can do next" if label == TAU
             else label)
    game = ""
    if (offers_b if who == "a" else offers_a) is None:
        # the other side has the trace too, but not from every state it may reach
        told = str(answer.details["explanation"])
        told = told[told.find("(the game:"):] if "(the game:" in told else ""
        game = (" in every state its internal steps may reach "
                + told.replace("the left side", names["a"]).replace("the right side",
                                                                   names["b"])).rstrip()
    details.update(trace=labels, side=who, label=label, a_trace=lines_a, b_trace=lines_b,
                   a_transitions=list(trace_a.names), b_transitions=list(trace_b.names),
                   explanation=f"after {'·'.join(before) or 'the start'}, {names[who]} can do "
                               f"{doing} and {other} cannot{game}")
    return Result("equivalence", Verdict.VIOLATED, stats,
                  trace=trace_a if who == "a" else trace_b, details=details)


def _short(value: object) -> str:
    """``repr(value)`` of a value read from a file, cut to one readable piece."""
    shown = repr(value)
    return shown if len(shown) <= 80 else f"{shown[:70]}... ({len(shown)} characters)"


def load_mapping(path: str | Path) -> tuple[dict[str, tuple[list[str], list[str]]],
                                            Equivalence | None]:
    """Read a mapping file of ``petriflow equiv``: ``(mapping, equivalence or None)``.

    The file is JSON (``.json``) or TOML (``.toml``) with a table ``labels``: per label, ``a``
    and ``b``, each an observation string or a list of them; an optional top-level
    ``equivalence`` (``"branching"``, ``"weak"``, ``"trace"``).  In TOML::

        equivalence = "trace"
        [labels.fetched]
        a = "fsm:ctl.fetch->deliver"
        b = ["activate:deliver"]
    """
    path = Path(path)
    if path.suffix.lower() not in (".json", ".toml"):
        raise CheckError(f"mapping file {str(path)!r}: unknown suffix {path.suffix!r}; "
                         f"give a .json or .toml file")
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise CheckError(f"cannot read mapping file {str(path)!r}: {error.strerror}") from error
    try:
        text = raw.decode("utf-8-sig")  # a byte-order mark, as some editors write, is fine
    except UnicodeDecodeError as error:
        raise CheckError(f"mapping file {str(path)!r} is not UTF-8 text: byte "
                         f"{raw[error.start]:#04x} at offset {error.start} cannot be decoded; "
                         f"save the file as UTF-8") from None
    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text)
    except (ValueError, RecursionError) as error:
        # ValueError: the decoders' own errors, and ints beyond Python's 4300 digits
        reason = str(error).partition("\n")[0]
        if isinstance(error, RecursionError):
            reason = "it nests too deeply"
        elif "integer string conversion" in reason:
            reason = "it holds a number of more than 4300 digits"
        raise CheckError(f"mapping file {str(path)!r} is not valid "
                         f"{path.suffix[1:].upper()}: {reason}") from None
    if not isinstance(data, dict) or not isinstance(data.get("labels"), dict):
        raise CheckError(f"mapping file {str(path)!r} needs a table 'labels': "
                         f"{{label: {{a: observation, b: observation}}}}")
    unknown = sorted(set(data) - {"labels", "equivalence"})
    if unknown:
        raise CheckError(f"mapping file {str(path)!r}: unknown key {unknown[0]!r}; keys are: "
                         f"labels, equivalence")
    equivalence = data.get("equivalence")
    if equivalence is not None and equivalence not in EQUIVALENCES:
        raise CheckError(f"mapping file {str(path)!r}: equivalence {_short(equivalence)} is "
                         f"unknown; choose one of: {', '.join(EQUIVALENCES)}")
    mapping: dict[str, tuple[list[str], list[str]]] = {}
    for label, entry in data["labels"].items():
        if not isinstance(entry, dict) or set(entry) != {"a", "b"}:
            raise CheckError(f"mapping file {str(path)!r}: label {label!r} needs exactly the "
                             f"keys a and b; got {_short(entry)}")
        pair = []
        for side in ("a", "b"):
            given = entry[side]
            group = [given] if isinstance(given, str) else given
            if not isinstance(group, list) or not group or not all(
                    isinstance(x, str) for x in group):
                raise CheckError(f"mapping file {str(path)!r}: label {label!r}, {side}: give "
                                 f"an observation string or a list of them; got "
                                 f"{_short(given)}")
            pair.append(group)
        mapping[label] = (pair[0], pair[1])
    return mapping, equivalence
