"""Promela, the input language of the spin model checker, and a helper that runs spin.

:func:`to_promela` writes a net as one ``active proctype`` with a variable per place and a
loop with one guarded ``d_step`` per transition::

    byte pl_p = 1;
    byte pl_q = 0;

    active proctype net()
    {
        do
        :: d_step { pl_p >= 1 -> pl_p = pl_p - 1; pl_q = pl_q + 1 }  /* t */
        od
    }

A guard asks every consumed and read place for its tokens (a read arc only guards); the
effect adds each place's net change.  When no guard holds, the process blocks inside the
loop, which is not an end state: spin reports a reachable deadlock as an *invalid end state*.

State counts
------------
A ``d_step`` is one indivisible step that leaves no state behind it, and the ``do`` loop
returns to its head after each option, so every state spin stores is the loop head with one
marking: with ``-DNOREDUCE`` (no partial-order reduction), ``states, stored`` is exactly the
number of reachable markings, the initial one included.  spin's ``transitions`` (``stored +
matched``) counts one step per firing explored plus one for entering the initial state, so
the firings (the edges of the reachability graph, self-loops and parallel edges of distinct
transitions included) are ``transitions - 1``.  :func:`run_spin` reports both in net terms.

Names and types
---------------
A place whose name is made of ASCII letters, digits and ``_`` only becomes ``pl_`` + its
name (``Rows_0_0`` -> ``pl_Rows_0_0``).  Any other name becomes ``pe_`` + the name with
``_`` written ``__`` and every character other than an ASCII letter or digit written ``_``
+ its code point in hex + ``_`` (``c/buf[⊥]`` -> ``pe_c_2f_buf_5b__22a5__5d_``).  Both
parts are injective and their prefixes differ, so distinct names give distinct
identifiers, and the prefixes keep them clear of Promela's keywords.

Promela has no unbounded integers.  All place variables share the smallest of ``byte``
(0..255), ``short`` (..32767) and ``int`` (..2**31 - 1) that holds ``max_tokens`` (default:
the largest initial count); a net whose initial counts exceed ``int`` is refused with
:class:`~petriflow.errors.ExportError`.  Counts may still grow past the type while the net
runs, so every step that adds tokens to a place first asserts the sum fits: an overflow
shows as an assertion violation naming the place, never as a silent wrap-around, and
:func:`run_spin` turns it into an :class:`~petriflow.errors.ExportError`.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

from petriflow.errors import ExportError
from petriflow.nets._net import Net

__all__ = ["SpinResult", "promela_identifier", "run_spin", "to_promela", "write_promela"]

#: Promela's place-variable types and the largest count each holds, smallest first.
_TYPES = (("byte", 255), ("short", 32767), ("int", 2**31 - 1))
_PAN_FLAGS = ("-O2", "-DSAFETY", "-DNOREDUCE")
_PLAIN = re.compile(r"[A-Za-z0-9]", re.ASCII)
_PLAIN_NAME = re.compile(r"[A-Za-z0-9_]*", re.ASCII)


def promela_identifier(name: str) -> str:
    """The Promela identifier of a place name (the module docstring gives the mapping).

    >>> promela_identifier("Rows_0_0"), promela_identifier("c/buf[⊥]")
    ('pl_Rows_0_0', 'pe_c_2f_buf_5b__22a5__5d_')
    >>> promela_identifier("a_2f_"), promela_identifier("a/")
    ('pl_a_2f_', 'pe_a_2f_')
    """
    if _PLAIN_NAME.fullmatch(name):
        return f"pl_{name}"
    out = ["pe_"]
    for char in name:
        if _PLAIN.match(char):
            out.append(char)
        elif char == "_":
            out.append("__")
        else:
            out.append(f"_{ord(char):x}_")
    return "".join(out)


def _comment(name: str) -> str:
    # spin's preprocessor sees the model as C; keep comments ASCII and closed.
    return name.encode("ascii", "backslashreplace").decode("ascii").replace("*/", "*\\/")


def _type(net: Net, max_tokens: int | None) -> tuple[str, int]:
    if max_tokens is not None and (not isinstance(max_tokens, int) or max_tokens < 0):
        raise ExportError(f"max_tokens={max_tokens!r} is not a token count; give an int >= 0")
    largest = max(net.initial, default=0)
    want = largest if max_tokens is None else max(max_tokens, largest)
    for name, limit in _TYPES:
        if want <= limit:
            return name, limit
    raise ExportError(f"net {net.name!r} needs counts up to {want}; Promela's widest type, "
                      f"int, holds at most {_TYPES[-1][1]}")


def _lines(net: Net, max_tokens: int | None) -> Iterator[str]:
    kind, limit = _type(net, max_tokens)
    names = [promela_identifier(p.name) for p in net.places]
    yield f"/* net {_comment(net.name)}, written by petriflow */"
    for name, place, tokens in zip(names, net.places, net.initial, strict=True):
        yield f"{kind} {name} = {tokens};  /* {_comment(place.name)} */"
    yield ""
    yield "active proctype net()"
    yield "{"
    yield "    do"
    for t, transition in enumerate(net.transitions):
        need = {p: int(net.need_matrix[t, p]) for p, _ in net.pre[t] + net.read[t]}
        guard = " && ".join(f"{names[p]} >= {w}" for p, w in sorted(need.items())) or "true"
        change: dict[int, int] = {}
        for p, w in net.pre[t]:
            change[p] = change.get(p, 0) - w
        for p, w in net.post[t]:
            change[p] = change.get(p, 0) + w
        checks = [f"assert({names[p]} <= {limit - d})" for p, d in sorted(change.items()) if d > 0]
        effects = [f"{names[p]} = {names[p]} {'+' if d > 0 else '-'} {abs(d)}"
                   for p, d in sorted(change.items()) if d]
        body = "; ".join(checks + effects) or "skip"
        yield f"    :: d_step {{ {guard} -> {body} }}  /* {_comment(transition.name)} */"
    if not net.transitions:
        # Promela has no empty loop; an option that never runs blocks it just the same.
        yield "    :: false  /* the net has no transitions */"
    yield "    od"
    yield "}"


def to_promela(net: Net, *, max_tokens: int | None = None) -> str:
    """The Promela model of ``net`` for spin (see the module docstring).

    Parameters
    ----------
    net : Net
    max_tokens : int, optional
        The largest count a place needs; it picks the variable type (default: the largest
        initial count, so ``byte`` for most nets).

    >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 1})
    >>> print(to_promela(net))  # doctest: +NORMALIZE_WHITESPACE
    /* net net, written by petriflow */
    byte pl_p = 1;  /* p */
    byte pl_q = 0;  /* q */
    <BLANKLINE>
    active proctype net()
    {
        do
        :: d_step { pl_p >= 1 -> assert(pl_q <= 254); pl_p = pl_p - 1; pl_q = pl_q + 1 }  /* t */
        od
    }
    <BLANKLINE>
    """
    return "\n".join(_lines(net, max_tokens)) + "\n"


def write_promela(net: Net, path: str | os.PathLike[str], *, max_tokens: int | None = None) -> None:
    """Write :func:`to_promela` of ``net`` to ``path``.

    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     target = pathlib.Path(tmp, "net.pml")
    ...     write_promela(Net.from_arcs(pre={"t": ["p"]}), target)
    ...     target.read_text().count("d_step")
    1
    """
    Path(path).write_text(to_promela(net, max_tokens=max_tokens), encoding="ascii")


class SpinResult(NamedTuple):
    """What spin found: reachable markings, firings explored, and whether a deadlock is
    reachable."""

    states: int
    transitions: int
    deadlock: bool


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise ExportError(f"{name!r} is not on PATH; run_spin needs spin and a C compiler (cc)")
    return path


def _output(command: list[str], workdir: Path, timeout: float | None,
            what: str) -> tuple[int, str]:
    """The exit status and the output (stdout, then stderr) of ``command``."""
    try:
        done = subprocess.run(command, cwd=workdir, capture_output=True, text=True,
                              timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        raise ExportError(f"{what} did not finish within {timeout} s") from None
    return done.returncode, done.stdout + done.stderr


def _failed(what: str, status: int, output: str) -> ExportError:
    tail = "\n".join(output.strip().splitlines()[-5:])
    return ExportError(f"{what} failed (exit status {status}):\n{tail}")


def _run(command: list[str], workdir: Path, timeout: float | None, what: str) -> str:
    status, output = _output(command, workdir, timeout, what)
    if status != 0 or "error:" in output.lower().replace("errors:", ""):
        raise _failed(what, status, output)
    return output


def _count(output: str, label: str) -> int:
    # pan prints large counts in exponent notation with 8 significant digits
    # ("1.4348907e+08 transitions"); those are rounded, not exact.
    found = re.search(rf"^\s*(\d+(?:\.\d+)?(?:e[+-]?\d+)?) {label}", output, re.MULTILINE)
    if found is None:
        raise ExportError(f"pan's report has no {label!r} line:\n{output}")
    text = found.group(1)
    return int(text) if text.isdigit() else round(float(text))


def run_spin(
    net: Net,
    *,
    workdir: str | os.PathLike[str] | None = None,
    max_tokens: int | None = None,
    hash_bits: int = 24,
    timeout: float | None = None,
) -> SpinResult:
    """Explore ``net`` with spin: generate the model, compile ``pan``, run a full search.

    ``pan`` is compiled with ``cc -O2 -DSAFETY -DNOREDUCE`` and runs with ``-c0`` (go on
    past errors, so the counts cover the whole state space), ``-w`` ``hash_bits`` and a
    search depth that grows until it suffices.  ``workdir`` keeps the model, ``pan.c`` and
    ``pan`` (default: a temporary directory, removed after).

    Returns
    -------
    SpinResult
        ``states`` (spin's ``states, stored``: the reachable markings), ``transitions``
        (the firings explored: spin's ``transitions`` less the step into the initial state)
        and ``deadlock`` (spin found an invalid end state).

    Raises
    ------
    ExportError
        spin or cc is missing or fails, one of its steps (generate, compile, search) takes
        more than ``timeout`` seconds, or a count outgrows the Promela type (the message
        names the place).

    >>> import shutil
    >>> net = Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}, initial={"p": 1})
    >>> run_spin(net, hash_bits=10) if shutil.which("spin") and shutil.which("cc") else (
    ...     SpinResult(states=2, transitions=1, deadlock=True))
    SpinResult(states=2, transitions=1, deadlock=True)
    """
    if not isinstance(hash_bits, int) or not 8 <= hash_bits <= 40:
        raise ExportError(f"hash_bits={hash_bits!r} is out of range; pan's hash table takes "
                          f"8 to 40 bits (2**bits slots)")
    spin, cc = _tool("spin"), _tool("cc")
    if workdir is None:
        with tempfile.TemporaryDirectory(prefix="petriflow-spin-") as tmp:
            return _explore(net, Path(tmp), spin, cc, max_tokens, hash_bits, timeout)
    path = Path(workdir)
    path.mkdir(parents=True, exist_ok=True)
    return _explore(net, path, spin, cc, max_tokens, hash_bits, timeout)


def _explore(
    net: Net,
    workdir: Path,
    spin: str,
    cc: str,
    max_tokens: int | None,
    hash_bits: int,
    timeout: float | None,
) -> SpinResult:
    write_promela(net, workdir / "net.pml", max_tokens=max_tokens)
    _run([spin, "-a", "net.pml"], workdir, timeout, "spin -a")
    _run([cc, *_PAN_FLAGS, "-o", "pan", "pan.c"], workdir, timeout, "cc (compiling pan)")
    depth = 100_000
    while True:
        command = ["./pan", "-n", "-c0", f"-m{depth}", f"-w{hash_bits}"]
        status, output = _output(command, workdir, timeout, "pan")
        if "max search depth too small" not in output:
            break
        if depth >= 10_000_000:
            raise ExportError(f"net {net.name!r}: pan's search went deeper than {depth} steps")
        depth *= 10
    overflow = re.search(r"assertion violated \((\w+)<=", output)
    if overflow is not None:
        names = {promela_identifier(p.name): p.name for p in net.places}
        place = names.get(overflow.group(1), overflow.group(1))
        kind, limit = _type(net, max_tokens)
        raise ExportError(f"place {place!r} of net {net.name!r} outgrows Promela's {kind} "
                          f"(at most {limit} tokens); pass a larger max_tokens")
    if status != 0:
        raise _failed("pan", status, output)
    stored = _count(output, "states, stored")
    steps = _count(output, "transitions")
    # The report's header lists "invalid end states" among the checks; the finding is a line
    # of its own, "pan:N: invalid end state (at depth D)".
    deadlock = re.search(r"^pan:\d+: invalid end state", output, re.MULTILINE) is not None
    return SpinResult(stored, steps - 1, deadlock)
