"""Graph files: a Python file that defines the graphs ``petriflow check`` and the runtime use.

A graph file gives its graphs in any of three ways, collected in this order:

1. a module-level ``graph`` (a :class:`Graph`);
2. a module-level ``graphs``: a list or tuple of graphs, or a ``{name: Graph}`` dict;
3. functions decorated with :func:`graph_factory`, called without arguments, in the order
   they are defined (for graphs that need parameters of their own or are costly to build).

The same graph object found twice (say, ``graph`` also listed in ``graphs``) counts once.

A file may also name the state machines its activity flow graphs implement, as a
module-level ``fsms``: ``{graph name: FSM}`` or ``{graph name: (FSM, FsmMapping)}``
(``petriflow check --property fsm-equivalence`` proves them).  :func:`load_graph_file`
gives the graphs, those FSMs and the file's namespace in one import.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import signal
import sys
import threading
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import FrameType, MappingProxyType, ModuleType
from typing import Any, TypeVar

from petriflow.errors import GraphFileError, PetriflowError
from petriflow.graph._graph import Graph

__all__ = ["GraphFile", "graph_factory", "load_graph_file", "load_graphs"]

F = TypeVar("F", bound=Callable[[], Graph])
T = TypeVar("T")
_MARK = "__petriflow_graph_factory__"


def graph_factory(fn: F) -> F:
    """Mark a function of a graph file as one that builds a graph (see :func:`load_graphs`).

    >>> @graph_factory
    ... def demo() -> Graph:
    ...     return Graph("demo")
    >>> demo().name
    'demo'
    """
    setattr(fn, _MARK, True)
    return fn


class _Interrupts:
    """Tells a real Ctrl-C from a ``KeyboardInterrupt`` the graph file raises itself.

    While active (in the main thread, where Python's own SIGINT handler is installed) a
    SIGINT is recorded before it raises, so the loader passes a real interrupt on (the
    command exits 130) and reports a raised one as the file's error.  Elsewhere every
    ``KeyboardInterrupt`` counts as real.
    """

    def __init__(self) -> None:
        self.real = True
        self.previous: Any = None

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        self.real = True
        raise KeyboardInterrupt

    def __enter__(self) -> _Interrupts:
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
            self.previous = signal.signal(signal.SIGINT, self._handler)
            self.real = False
        return self

    def __exit__(self, *exc: object) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)


def _text(error: BaseException) -> str:
    """The first line of ``str(error)``, at most 200 characters (the traceback has it all),
    even when its ``__str__`` fails."""
    try:
        text = str(error)
    except Exception:
        return "(its message cannot be printed)"
    first, _, rest = text.strip().partition("\n")
    if len(first) > 200:
        first, rest = first[:200], "cut"
    return first + (" ..." if rest.strip() else "")


#: petriflow's own folder: frames of its modules that call the user's code are not shown.
_PACKAGE = tuple({str(Path(__file__).parents[1]) + os.sep,
                  str(Path(__file__).resolve().parents[1]) + os.sep})


def _own_traceback(error: BaseException, path: Path) -> str:
    """``error`` as Python prints it, without the leading frames of petriflow (the loader,
    the command calling a mission's ``build``) and of importlib: the frames shown start
    where the user's code starts."""
    tb = error.__traceback__
    while tb is not None and tb.tb_frame.f_code.co_filename.startswith((*_PACKAGE, "<frozen ")):
        tb = tb.tb_next
    try:
        return "".join(traceback.format_exception(type(error), error, tb))
    except Exception:
        return f"{type(error).__name__}: {_text(error)}\n"


def run_user_code(path: Path, shown: str, element: str, what: str,
                   code: Callable[[], T]) -> T:
    """``code()``, the graph file's own code; whatever it raises but a petriflow error or a
    real Ctrl-C becomes one :class:`GraphFileError` naming the file, ``element`` and the
    line, with the file's traceback on ``source_traceback``."""
    with _Interrupts() as interrupts:
        try:
            return code()
        except PetriflowError as error:
            # the error names node, port and rule; the note says where the file made it
            line = _lineno(error, path)
            if line is not None and not isinstance(error, GraphFileError):
                error.add_note(f"raised at {shown}:{line}")
            raise
        except BaseException as error:
            if isinstance(error, KeyboardInterrupt) and interrupts.real:
                raise
            if isinstance(error, SystemExit):
                cause = (f"SystemExit: the file exits (sys.exit({error.code!r})); a graph "
                         f"file defines graphs, it must not exit")
            else:
                text = _text(error)
                cause = type(error).__name__ + (f": {text}" if text else "")
            raise GraphFileError(f"{what}{_line(error, path)}: {cause}", file=shown,
                                 element=element,
                                 source_traceback=_own_traceback(error, path)) from error


def _import(path: Path, shown: str) -> ModuleType:
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:10]
    name = f"petriflow_graphfile_{path.stem}_{digest}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise GraphFileError(f"cannot import {shown!r}: not a Python file", file=shown)
    module = importlib.util.module_from_spec(spec)
    loader = spec.loader
    # Registered before running, so that annotations and dataclasses of the file resolve
    # their module; the file's folder is importable so it can import its neighbours.  No
    # bytecode is cached: a command writes nothing but the output it is given, and a
    # __pycache__ folder beside the user's file would be something else.
    sys.modules[name] = module
    folder, bytecode = str(path.parent), sys.dont_write_bytecode
    sys.path.insert(0, folder)
    sys.dont_write_bytecode = True
    try:
        run_user_code(path, shown, "import", f"cannot import {shown!r}",
                       lambda: loader.exec_module(module))
    except BaseException:
        sys.modules.pop(name, None)
        raise
    finally:
        sys.dont_write_bytecode = bytecode
        if folder in sys.path:
            sys.path.remove(folder)
    return module


def _line(error: BaseException, path: Path) -> str:
    """`` (line N)`` of the innermost frame of the file in the traceback, if any."""
    line = _lineno(error, path)
    return "" if line is None else f" (line {line})"


def _lineno(error: BaseException, path: Path) -> int | None:
    line = None
    tb = error.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code.co_filename == str(path):
            line = tb.tb_lineno
        tb = tb.tb_next
    if line is None and isinstance(error, SyntaxError):
        line = error.lineno
    return line


def _is_factory(value: object) -> bool:
    # A module-level object of the file may answer getattr with anything or raise.
    try:
        return callable(value) and getattr(value, _MARK, False) is True
    except Exception:
        return False


def _call_factory(attr: str, factory: Callable[..., object], path: Path, shown: str) -> object:
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):
        signature = None
    if signature is not None:
        try:
            signature.bind()
        except TypeError:
            raise GraphFileError(f"{shown!r}: graph factory {attr}{signature} needs arguments; "
                                 f"a graph factory is called with none (give its parameters "
                                 f"defaults)", file=shown, element=f"{attr}()") from None
    return run_user_code(path, shown, f"{attr}()",
                          f"{shown!r}: graph factory {attr}() failed", factory)


def _check(value: object, what: str, path: Path) -> Graph:
    if not isinstance(value, Graph):
        raise GraphFileError(f"{str(path)!r}: {what} is {type(value).__name__}, not a Graph",
                             file=str(path))
    return value


@dataclass(frozen=True)
class GraphFile:
    """What one import of a graph file gives: its ``(name, graph)`` pairs in the order of
    :func:`load_graphs`, the ``fsms`` it names (``{graph name: FSM or (FSM, mapping)}``,
    checked to be a mapping only), and its module ``namespace`` for conventions of the
    commands (read-only)."""

    path: Path
    graphs: tuple[tuple[str, Graph], ...]
    fsms: Mapping[str, Any]
    namespace: Mapping[str, Any]

    def graph(self, name: str | None = None) -> Graph:
        """The graph called ``name``, or the only one when ``name`` is ``None``.

        Raises :class:`~petriflow.errors.GraphFileError` naming the file and the graphs it
        has when there is no such graph, or several and no name.
        """
        names = ", ".join(n for n, _ in self.graphs)
        if name is None:
            if len(self.graphs) > 1:
                raise GraphFileError(f"{str(self.path)!r} defines {len(self.graphs)} graphs "
                                     f"({names}); choose one", file=str(self.path))
            return self.graphs[0][1]
        for found, g in self.graphs:
            if name in (found, g.name):
                return g
        raise GraphFileError(f"{str(self.path)!r} has no graph {name!r}; it defines: {names}",
                             file=str(self.path))


def load_graphs(path: str | Path) -> list[tuple[str, Graph]]:
    """The ``(name, graph)`` pairs a graph file defines, in the order described above.

    Raises :class:`~petriflow.errors.GraphFileError` (one line, naming the file) when the
    file does not exist, fails to import or defines no graph.  Petriflow errors raised while
    the file builds its graphs (a :class:`~petriflow.errors.GraphError` naming node, port
    and rule) pass through unchanged.

    >>> load_graphs("missing.py")
    Traceback (most recent call last):
    ...
    petriflow.errors.GraphFileError: cannot import 'missing.py': no such file
    """
    return list(load_graph_file(path).graphs)


def load_graph_file(path: str | Path) -> GraphFile:
    """Import a graph file once: its graphs (as :func:`load_graphs`), its ``fsms`` and its
    namespace.

    >>> load_graph_file("missing.py")
    Traceback (most recent call last):
    ...
    petriflow.errors.GraphFileError: cannot import 'missing.py': no such file
    """
    path = Path(path)
    if not path.is_file():
        raise GraphFileError(f"cannot import {str(path)!r}: no such file", file=str(path))
    shown, real = str(path), path.resolve()
    module = _import(real, shown)
    found: list[tuple[str, Graph]] = []
    ns: dict[str, Any] = vars(module)
    if "graph" in ns:
        g = _check(ns["graph"], "'graph'", path)
        found.append((g.name, g))
    if "graphs" in ns:
        many = ns["graphs"]
        if isinstance(many, Mapping):
            # a Mapping of the file's own making runs its code while it is read
            found += run_user_code(real, shown, "graphs", f"{shown!r}: reading 'graphs' failed",
                                    lambda: [(str(k), _check(v, f"graphs[{k!r}]", path))
                                             for k, v in many.items()])
        elif isinstance(many, list | tuple):
            found += [(g.name, g) for g in (_check(v, f"graphs[{i}]", path)
                                            for i, v in enumerate(many))]
        else:
            raise GraphFileError(f"{shown!r}: 'graphs' is {type(many).__name__}; give a "
                                 f"list, tuple or dict of graphs", file=shown)
    # a copy: a factory may assign module globals while it runs
    for attr, value in list(ns.items()):
        if _is_factory(value):
            g = _check(_call_factory(attr, value, real, shown), f"the result of {attr}()", path)
            found.append((g.name, g))
    unique: list[tuple[str, Graph]] = []
    for name, g in found:
        if all(g is not other for _, other in unique):
            unique.append((name, g))
    if not unique:
        raise GraphFileError(f"{str(path)!r} defines no graph; give it a module-level "
                             f"'graph' or 'graphs', or a function decorated with "
                             f"@petriflow.graph_factory", file=str(path))
    fsms = ns.get("fsms", {})
    if not isinstance(fsms, Mapping):
        raise GraphFileError(f"{shown!r}: 'fsms' is {type(fsms).__name__}; give a dict "
                             f"{{graph name: FSM}}", file=shown)
    copied = run_user_code(real, shown, "fsms", f"{shown!r}: reading 'fsms' failed",
                            lambda: dict(fsms))
    return GraphFile(path, tuple(unique), MappingProxyType(copied), MappingProxyType(ns))
