"""The firing of each step written out as Python, once per net, for the hot loop.

The loop of ``_firing`` fires a transition by walking its input and output places and, for
each place that empties or fills, the transitions that need it.  Those walks are the same
on every firing of the same step, so :func:`compile_steps` writes each step's firing out
as straight-line code over the loop's tables (the place and transition numbers are
constants in it) and compiles it once.  A compiled step does exactly what the walk does,
in the same order, so that the enabled list, and with it the seeded scheduler's choices,
come out the same; the loop's walk stays for ``fused=False`` (the reference the tests
compare against).

A compiled step takes ``(marks, missing, pos, sched, armed, vals)`` and returns ``None``,
or, when a place received a second token, ``(place, transition)``: the place and the member
of the step that marked it (the caller reports the unsafe net as the walk would).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from petriflow.runtime._plan import Fused

__all__ = ["CompiledStep", "compile_steps", "unlist"]

CompiledStep = Callable[[list[int], list[int], list[int], list[int], list[bool], list[Any]],
                        tuple[int, int] | None]

_ARGS = "marks, missing, pos, sched, armed, vals"


#: a place with more needers than this gets a loop over them, not a line each: a shared
#: place (a lock, a busy place) would otherwise write out the same lines many times
UNROLL = 2


def unlist(u: int, pos: list[int], sched: list[int]) -> None:
    """Take ``u`` out of the enabled list ``sched`` (``pos``: each transition's index in
    it, ``-1`` when not in it), moving its last entry into the gap: what a firing that
    disables ``u`` does, rarely enough for a call."""
    i = pos[u]
    last = sched.pop()
    if last != u:
        sched[i] = last
        pos[last] = i
    pos[u] = -1


def _each(needers: Sequence[int], body: Sequence[str], indent: str, out: list[str]) -> None:
    """``body`` (lines over ``{u}``) for each of ``needers``: written out for a few, a loop
    over the constant tuple for more."""
    if len(needers) > UNROLL:
        out.append(f"{indent}for u in {tuple(needers)}:")
        out.extend(f"{indent}    {line.format(u='u')}" for line in body)
        return
    for u in needers:
        out.extend(f"{indent}{line.format(u=u)}" for line in body)


def _unmark(p: int, needers: Sequence[int], out: list[str]) -> None:
    out.append(f"    c = marks[{p}] - 1")
    out.append(f"    marks[{p}] = c")
    if needers:
        out.append("    if not c:")
        _each(needers, ("missing[{u}] += 1", "if pos[{u}] >= 0: unlist({u}, pos, sched)"),
              "        ", out)


def _mark(p: int, by: int, needers: Sequence[int], out: list[str]) -> None:
    out.append(f"    c = marks[{p}] + 1")
    out.append(f"    marks[{p}] = c")
    out.append(f"    if c != 1: return ({p}, {by})")
    _each(needers, ("m = missing[{u}] - 1", "missing[{u}] = m",
                    "if not m and armed[{u}]: pos[{u}] = len(sched); sched.append({u})"),
          "    ", out)


def _source(name: str, pre: Sequence[int], inner: Sequence[int],
            moves: Sequence[tuple[int, int]], clears: Sequence[int], post: Sequence[int],
            needers: Sequence[Sequence[int]], by: dict[int, int]) -> str:
    """``by``: the member of the step that marks each place of ``inner`` and ``post``."""
    out = [f"def {name}({_ARGS}):"]
    for p in pre:
        _unmark(p, needers[p], out)
    for p in inner:  # marked and consumed on the way: a token already there is a second
        out.append(f"    if marks[{p}]:")
        out.append(f"        marks[{p}] += 1")
        out.append(f"        return ({p}, {by[p]})")
    for s, d in moves:
        out.append(f"    vals[{d}] = vals[{s}]")
    for s in clears:
        out.append(f"    vals[{s}] = None")
    for p in post:
        _mark(p, by[p], needers[p], out)
    out.append("    return None")
    return "\n".join(out)


def compile_steps(pre: Sequence[Sequence[int]], post: Sequence[Sequence[int]],
                  needers: Sequence[Sequence[int]],
                  moves: Sequence[Sequence[tuple[int, int]]],
                  clears: Sequence[Sequence[int]],
                  steps: Sequence[Fused | None]) -> list[CompiledStep]:
    """Per transition, its firing (its fused step's, where it heads one) as a function.

    ``pre``, ``post``, ``needers``, ``moves`` and ``clears`` are the loop's tables
    (``_state``); ``steps`` the fused steps (:func:`~petriflow.runtime._plan.fused_steps`).
    The inner places of a fused step are checked before its moves, as the loop does.  Each
    function is compiled when its transition first fires (it then takes its own place in
    the list): a net's many transitions that never fire, or fire once, cost nothing.

    >>> fire = compile_steps([(0,)], [(1,)], [(0,), ()], [((0, 1),)], [(0,)], [None])
    >>> marks, missing, pos, sched, vals = [1, 0], [0], [0], [0], ["m", None, None]
    >>> fire[0](marks, missing, pos, sched, [True], vals), marks, missing, pos, sched, vals
    (None, [0, 1], [1], [-1], [], [None, 'm', None])
    >>> fire[0]([1, 1], [0], [0], [0], [True], vals)  # the output place already marked
    (1, 0)
    """
    compiled: list[CompiledStep] = []

    def first(t: int) -> CompiledStep:
        def fire(*tables: Any) -> tuple[int, int] | None:
            step = steps[t]
            if step is None:
                source = _source(f"t{t}", pre[t], (), moves[t], clears[t], post[t],
                                 needers, dict.fromkeys(post[t], t))
            else:
                by = {p: u for u in step.seq for p in post[u]}  # in a 1-safe step, one each
                source = _source(f"t{t}", pre[t], step.inner, step.moves, step.clears,
                                 step.post, needers, by)
            namespace: dict[str, Any] = {"unlist": unlist}
            exec(compile(source, f"<petriflow step {t}>", "exec"), namespace)
            compiled[t] = namespace[f"t{t}"]
            return compiled[t](*tables)
        return fire

    compiled.extend(first(t) for t in range(len(steps)))
    return compiled
