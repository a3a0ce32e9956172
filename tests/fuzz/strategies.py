"""Hypothesis strategies for bad input: garbled PNML, graph files that misbehave, mapping
files and command lines, and the one oracle every fuzz test shares (:func:`outcome_of_main`).

The fuzz tests (``tests/fuzz/test_*_fuzz.py``) draw a few dozen examples each, so the suite
stays fast; ``python -m tests.fuzz.campaign N`` draws about N per test through the same
tests and counts the outcomes by kind.  An outcome is a short string: ``"ok"``,
``"refused"`` (a clear error), ``"violated"``, ``"inconclusive"``, or a failure:
``"crash: <type>"`` (an exception escaped), ``"internal error"`` (exit 70), ``"leak"`` (a
traceback of petriflow's own frames for bad input), ``"bad message"`` (a refusal that is not
one line naming the input).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path

from hypothesis import strategies as st

import petriflow
from petriflow.cli import main
from petriflow.nets import Net
from petriflow.nets.pnml import PTNET_TYPE, to_pnml
from tests.properties.strategies import nets

__all__ = ["FAILURES", "OUTCOMES", "REASONS", "WITNESSES", "cli_arguments", "examples",
           "graph_file_sources", "mapping_texts", "numbers", "outcome_of_main",
           "pnml_documents", "record"]

#: The folder of petriflow's own modules: a traceback line in it is an internal frame.
PACKAGE = str(Path(petriflow.__file__).resolve().parent)

#: Outcome counts of every example drawn in this process (the campaign prints them).
OUTCOMES: Counter[str] = Counter()
#: The failing kinds; a fuzz test asserts its outcome is none of them.
FAILURES = ("crash", "internal error", "leak", "bad message")


def examples(default: int) -> int:
    """Examples per fuzz test: ``default``, or ``PETRIFLOW_FUZZ_EXAMPLES`` for a campaign."""
    return int(os.environ.get("PETRIFLOW_FUZZ_EXAMPLES", default))


#: The refusals of the command by their first line, quoted names and numbers elided.
REASONS: Counter[str] = Counter()
#: The first input of each failing outcome (the campaign shows them).
WITNESSES: dict[str, str] = {}


def record(kind: str, outcome: str, example: object = None) -> None:
    """Count ``outcome`` under ``kind``; outside a campaign (``PETRIFLOW_FUZZ_CAMPAIGN``
    unset), fail on a failing outcome."""
    key = f"{kind}: {outcome}"
    OUTCOMES[key] += 1
    if outcome.startswith(FAILURES):
        WITNESSES.setdefault(key, repr(example)[:2000])
        if "PETRIFLOW_FUZZ_CAMPAIGN" not in os.environ:
            raise AssertionError(key)


# -- numbers and PNML ------------------------------------------------------------------------

#: Texts for a count or weight: right, wrong, huge, of another script, empty.
numbers = st.one_of(
    st.integers(0, 5).map(str),
    st.sampled_from([str(2**63 - 1), str(2**63), str(2**64), "9" * 5000, "0" * 4400 + "1",
                     "-1", "0", "1e3", "1.5", " 7 ", "", "٣", "0x10", "+3", "NaN", "1_000",
                     "&#51;", "<text>1</text>"]),
    st.integers(-(2**70), 2**70).map(str),
)


def _mcc_style(tokens: str, weight: str) -> str:
    return (f'<?xml version="1.0"?>\n<pnml xmlns="http://www.pnml.org/version-2009/grammar/'
            f'pnml">\n<net id="n" type="{PTNET_TYPE}"><name><text>a/b</text></name>\n'
            f'<page id="g">\n<place id="p"><initialMarking><text>{tokens}</text>'
            f'</initialMarking></place>\n<place id="q"/>\n<transition id="t"/>\n'
            f'<referencePlace id="r" ref="q"/>\n<arc id="a1" source="p" target="t">'
            f'<inscription><text>{weight}</text></inscription></arc>\n'
            f'<arc id="a2" source="t" target="r"/>\n</page>\n</net>\n</pnml>\n')


def _nest(text: str, depth: int) -> str:
    start = text.find('<page id="')
    end = text.rfind("</page>")
    if start < 0 or end < 0:
        return text
    opened = "".join(f'<page id="deep{i}">' for i in range(depth))
    return text[:start] + opened + text[start:end] + "</page>" * depth + text[end:]


_TAGS = ["place", "transition", "arc", "page", "net", "pnml", "text", "initialMarking",
         "inscription", "referencePlace", "referenceTransition", "toolspecific", "read", "name"]


@st.composite
def _mutated(draw: st.DrawFn, text: str) -> bytes:
    """``text`` after one to three mutations, as bytes."""
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["truncate", "splice", "number", "nest", "duplicate",
                                     "drop id", "rename", "attribute", "bytes", "entity",
                                     "encoding"]))
        if kind == "truncate":
            text = text[:draw(st.integers(0, len(text)))]
        elif kind == "splice":
            at = draw(st.integers(0, len(text)))
            cut = draw(st.integers(0, 40))
            text = text[:at] + draw(st.text(max_size=20)) + text[at + cut:]
        elif kind == "number":
            text = re.sub(r"(?<=<text>)[0-9]+(?=</text>)", lambda _: draw(numbers), text)
            text = re.sub(r'(?<=weight=")[0-9]+|(?<=consume=")[0-9]+', lambda _: draw(numbers),
                          text)
        elif kind == "nest":
            text = _nest(text, draw(st.sampled_from([1, 30, 1000, 2000])))
        elif kind == "duplicate":
            lines = text.splitlines()
            if lines:
                i = draw(st.integers(0, len(lines) - 1))
                lines.insert(draw(st.integers(0, len(lines))), lines[i])
            text = "\n".join(lines)
        elif kind == "drop id":
            spots = [m.start() for m in re.finditer(r' (id|ref|source|target)="[^"]*"', text)]
            if spots:
                at = draw(st.sampled_from(spots))
                text = text[:at] + re.sub(r'^ \w+="[^"]*"', "", text[at:], count=1)
        elif kind == "rename":
            old, new = draw(st.sampled_from(_TAGS)), draw(st.sampled_from(_TAGS))
            text = re.sub(rf"(</?){old}\b", rf"\g<1>{new}", text)
        elif kind == "attribute":
            value = draw(st.sampled_from(["", "p", "t", "n", "a1", "r", "x y", "r2",
                                          PTNET_TYPE + "x", "1", "2"]))
            name = draw(st.sampled_from(["id", "ref", "source", "target", "type", "tool",
                                         "version", "name"]))
            text = re.sub(rf'{name}="[^"]*"', f'{name}="{value}"', text,
                          count=draw(st.integers(0, 3)))
        elif kind == "entity":
            laughs = "".join(f'<!ENTITY e{i} "{f"&e{i - 1};" * 10 if i else "lol"}">'
                             for i in range(draw(st.integers(1, 8))))
            text = re.sub(r"<pnml", f"<!DOCTYPE pnml [{laughs}]>\n<pnml", text, count=1)
            text = text.replace("<text>a/b</text>", f"<text>&e{laughs.count('ENTITY') - 1};"
                                                    f"</text>")
        elif kind == "encoding":
            declared = draw(st.sampled_from(["utf-8", "latin-1", "utf-16", "ascii", "bogus"]))
            text = re.sub(r"^<\?xml[^>]*\?>", f'<?xml version="1.0" encoding="{declared}"?>',
                          text)
    data = text.encode("utf-8", "surrogatepass")
    if draw(st.booleans()) and data:
        at = draw(st.integers(0, len(data)))
        data = data[:at] + draw(st.binary(max_size=6)) + data[at:]
    return data


@st.composite
def _petriflow_written(draw: st.DrawFn) -> str:
    net: Net = draw(nets(max_places=4, max_transitions=3))
    return to_pnml(net)


#: PNML documents, mostly garbled: random bytes, or a valid document (petriflow's own, with
#: its toolspecific data, or in the MCC style with references and a '/' in its name) after
#: mutations of every family issue 13 lists.
pnml_documents = st.one_of(
    st.binary(max_size=200),
    st.builds(_mcc_style, numbers, numbers).flatmap(_mutated),
    _petriflow_written().flatmap(_mutated),
    st.builds(_mcc_style, numbers, numbers).map(str.encode),
)


# -- graph files -----------------------------------------------------------------------------

_GOOD_GRAPH = '''
from petriflow import Graph, node

@node
def src() -> int:
    return 1

@node
def sink(x: int) -> None:
    pass

def chain(name):
    g = Graph(name)
    g.connect(g.add(src, "s").out, g.add(sink, "d").x)
    return g
'''

#: Statements a graph file may run at import, or in a factory's body; most misbehave.
_STATEMENTS = [
    "graph = chain('g')",
    "graphs = {'a/b': chain('x'), 'c d': chain('y')}",
    "graphs = [chain('l1'), chain('l2')]",
    "graphs = 3",
    "graph = 'not a graph'",
    "fsms = [1]",
    "fsms = {'g': 7}",
    "import sys\nsys.exit()",
    "import sys\nsys.exit(0)",
    "import sys\nsys.exit('message')",
    "raise SystemExit(5)",
    "raise KeyboardInterrupt",
    "raise GeneratorExit",
    "raise BaseException('base')",
    "raise ValueError('first\\nsecond')",
    "raise RuntimeError('x' * 10000)",
    "class E(Exception):\n    def __str__(self):\n        raise RuntimeError('no str')\nraise E()",
    "def f(n):\n    return f(n + 1)\nf(0)",
    "x = 1 / 0",
    "import no_such_module_anywhere",
    "undefined_name",
    "raise MemoryError",
    "def broken(:\n    pass",
    "x = " + "(" * 300 + ")" * 300,
    "x = " + "-" * 20000 + "1",
    "MISSION_TIME = 5\nbuild = 3",
    "MISSION_TIME = float('nan')",
    "MISSION_TIME = 1\ndef build(echo):\n    raise SystemExit(2)",
    "import petriflow\n@petriflow.graph_factory\ndef f():\n    raise RuntimeError('factory')",
    "import petriflow\n@petriflow.graph_factory\ndef f(x):\n    return chain('f')",
    "import petriflow\n@petriflow.graph_factory\ndef f():\n    return f()",
    "import petriflow\n@petriflow.graph_factory\ndef f():\n    raise SystemExit(1)",
    "import petriflow\n@petriflow.graph_factory\ndef f():\n    return None",
    "import petriflow\n@petriflow.graph_factory\ndef f():\n    return chain('fac')",
    "import petriflow\n@petriflow.graph_factory\ndef f():\n    global g2\n    g2 = 1\n"
    "    return chain('fac2')",
    "class M(dict):\n    def items(self):\n        raise OSError('items')\ngraphs = M(a=1)",
    "class A:\n    def __getattr__(self, name):\n        raise ZeroDivisionError\nthing = A()",
]


@st.composite
def graph_file_sources(draw: st.DrawFn) -> bytes:
    """The bytes of a graph file: the good header, then statements that may misbehave; now
    and then not UTF-8."""
    body = draw(st.lists(st.sampled_from(_STATEMENTS), min_size=1, max_size=4))
    data = (_GOOD_GRAPH + "\n".join(body) + "\n").encode("utf-8")
    if draw(st.sampled_from([False] * 9 + [True])):
        data = b"x = '\xff\xfe'\n" + data
    return data


# -- mapping files ---------------------------------------------------------------------------

_MAPPING_PIECES = [
    "[labels.up]\na = 'x:y'\nb = 'x:z'\n", "[labels]\n", "labels = 1\n",
    "equivalence = 'trace'\n", "equivalence = ['trace']\n", "equivalence = 3\n",
    "extra = 1\n", "[labels.l]\na = []\nb = 'q'\n", "[labels.l]\na = 1\n",
    "[labels.l]\na = {x = 1}\nb = 'y'\n", "x = " + "[" * 2000 + "\n",
    "n = " + "9" * 5000 + "\n", "[[labels]]\n", "a = 'unterminated\n", "\ufeff",
]


@st.composite
def mapping_texts(draw: st.DrawFn) -> tuple[str, bytes]:
    """A mapping file: its suffix and its bytes (TOML or JSON, often broken)."""
    suffix = draw(st.sampled_from([".toml", ".json", ".TOML", ".yaml"]))
    if suffix.lower() == ".json":
        text = draw(st.one_of(
            st.sampled_from(['{"labels": {"up": {"a": "x", "b": "y"}}}', '{"labels": []}',
                             "[" * 5000, '{"labels": ' + "9" * 5000 + "}", "{", "null",
                             '{"labels": {"u": {"a": "x", "b": [1]}}, "equivalence": {}}']),
            st.text(max_size=60)))
    else:
        text = "".join(draw(st.lists(st.sampled_from(_MAPPING_PIECES), max_size=4)))
    data = text.encode("utf-8", "surrogatepass")
    encoding = draw(st.sampled_from(["utf-8", "utf-8", "utf-16", "latin-1 junk", "cut"]))
    if encoding == "utf-16":
        data = text.encode("utf-16", "surrogatepass")
    elif encoding == "latin-1 junk":
        data = data + b"\xe9\xff"
    elif encoding == "cut" and data:
        data = data[: draw(st.integers(0, len(data)))]
    return suffix, data


# -- command lines -----------------------------------------------------------------------------

#: Values an option may get: right ones and every kind of wrong one.
_VALUES = st.sampled_from(["0", "1", "5", "-1", "2.5", "inf", "-inf", "nan", "1e400", "1e-300",
                           "", "abc", "9" * 5000, str(2**64), "0x10", "٣", "--", "-o"])

#: ``(command, options with a value, flags)``.
_COMMANDS = {
    "info": ([], ["--json"]),
    "render": (["-o", "--output"], ["--net", "--enabled"]),
    "export": (["-o", "--output", "--max-tokens"], ["--pnml", "--promela"]),
    "check": (["--property", "--max-states", "--timeout", "--equivalence", "--prune",
               "--render-trace"], ["--no-por", "--no-structural", "--json"]),
    "equiv": (["--map", "--equivalence", "--max-states", "--timeout"], ["--no-por", "--json"]),
    "run": (["--graph", "--steps", "--duration", "--seed", "--scheduler", "--on-error",
             "--record", "--plot"], ["--sim-clock", "--progress", "--no-progress"]),
}

_SPECIAL = {
    "--property": ["deadlock", "safe,live", "reversible", "fsm-equivalence", "fast", ",",
                   "deadlock,deadlock"],
    "--equivalence": ["branching", "weak", "trace", "strong"],
    "--scheduler": ["sequential", "threaded", "random"],
    "--on-error": ["stop", "disable", "ignore"],
    "--prune": ["relay", "nobody", ","],
}

#: Budgets appended last (argparse keeps the last value), so a search always ends.
_BUDGET = {"check": ["--max-states", "3000", "--timeout", "5"],
           "equiv": ["--max-states", "3000", "--timeout", "5"],
           "run": ["--steps", "40", "--duration", "1", "--sim-clock", "--no-progress",
                   "--scheduler", "sequential"]}


@st.composite
def cli_arguments(draw: st.DrawFn, files: Sequence[str], outputs: Callable[[str], str]
                  ) -> list[str]:
    """A command line: a command (rarely an unknown one), a file of ``files``, and random
    options; output options name files made by ``outputs(suffix)``."""
    command = draw(st.sampled_from([*_COMMANDS, "frobnicate", "--version", "-h"]))
    if command not in _COMMANDS:
        return [command]
    valued, flags = _COMMANDS[command]
    argv = [command]
    if command == "equiv":
        argv += [draw(st.sampled_from(files)), draw(st.sampled_from(files))]
    elif draw(st.integers(0, 19)):
        argv.append(draw(st.sampled_from(files)))
    for _ in range(draw(st.sampled_from([0, 0, 1, 1, 2, 3, 4]))):
        if flags and draw(st.booleans()):
            argv.append(draw(st.sampled_from(flags)))
        elif valued:
            option = draw(st.sampled_from(valued))
            if option in ("-o", "--output", "--render-trace", "--record", "--plot"):
                value = outputs(draw(st.sampled_from([".dot", ".svg", ".pnml", ".pml",
                                                      ".json", ".png", ".txt", "/", ""])))
            elif option == "--map":
                value = draw(st.sampled_from(files))
            elif option in _SPECIAL:
                value = draw(st.sampled_from(_SPECIAL[option]))
            elif draw(st.booleans()):
                value = draw(st.sampled_from(["1", "2", "5", "30", "0.5"]))
            else:
                value = draw(_VALUES)
            argv += [option, value] if draw(st.integers(0, 9)) else [option]
    if command in ("render", "export") and draw(st.integers(0, 9)):
        argv += ["-o", outputs(".dot" if command == "render" else ".pnml")]
    if command == "export" and draw(st.integers(0, 9)):
        argv.append(draw(st.sampled_from(["--pnml", "--promela"])))
    if command == "equiv" and draw(st.integers(0, 9)):
        argv += ["--map", draw(st.sampled_from(files))]
    return argv + _BUDGET.get(command, [])


def outcome_of_main(argv: list[str]) -> str:
    """Run ``petriflow.cli.main(argv)`` with its output captured; the outcome's kind."""
    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = main(argv)
    except BaseException as error:  # the oracle: nothing may escape main
        return f"crash: {type(error).__name__}"
    text = err.getvalue()
    if status == 70:
        return "internal error"
    if status not in (0, 1, 2, 3):
        return f"crash: exit {status}"
    if status == 2:
        if any(line.startswith(f'  File "{PACKAGE}') for line in text.splitlines()):
            return "leak"
        first = text.splitlines()[0] if text else ""
        if not (first.startswith(("petriflow", "usage: petriflow"))):
            return "bad message"
        REASONS[re.sub(r"'[^']*'|\"[^\"]*\"|\d+", "…", first)[:110]] += 1
        return "refused"
    return {0: "ok", 1: "violated", 3: "inconclusive"}[status]
