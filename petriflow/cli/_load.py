"""Turning a file named on the command line into the nets a sub-command works on.

Every sub-command that takes a ``FILE`` (``info``, ``render``, ``export``, ``check``) calls
:func:`load_nets`, so all of them accept the same inputs and refuse the others with the same
one-line message.  A new input format plugs in at one place: one entry in :data:`_LOADERS`
mapping its suffix to a function ``Path -> list[tuple[str, Net]]`` (graph files, ``.py``,
will map to "load the graphs, compile each").
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from petriflow.errors import PetriflowError
from petriflow.nets import Net

__all__ = ["load_nets"]


def _load_pnml(path: Path) -> list[tuple[str, Net]]:
    # Imported here so that commands which never read PNML do not pay for the XML stack.
    from petriflow.nets.pnml import read_pnml

    net = read_pnml(path)
    return [(net.name or path.stem, net)]


def _load_graph_file(path: Path) -> list[tuple[str, Net]]:
    # The colour level is what the runtime executes (⊥, pruning, activity), so it is the
    # net every command proves, renders and exports for a graph file.
    from petriflow.compile import compile_graph
    from petriflow.graph import load_graphs

    return [(name, compile_graph(graph, colours=True)) for name, graph in load_graphs(path)]


#: Input suffix (lower case, with the dot) -> loader; the one place new formats plug in.
_LOADERS: dict[str, Callable[[Path], list[tuple[str, Net]]]] = {
    ".pnml": _load_pnml,
    ".py": _load_graph_file,
}


def load_nets(path: str | Path) -> list[tuple[str, Net]]:
    """The ``(name, net)`` pairs a file holds, in the order the file gives them.

    Raises :class:`~petriflow.errors.PetriflowError` naming the file when it does not exist
    or its suffix is not one petriflow reads; the format's own errors (``PnmlError`` ...)
    pass through unchanged.

    >>> load_nets("model.txt")
    Traceback (most recent call last):
    ...
    petriflow.errors.PetriflowError: cannot read 'model.txt': unknown suffix '.txt'; \
petriflow reads .pnml, .py files
    """
    path = Path(path)
    loader = _LOADERS.get(path.suffix.lower())
    if loader is None:
        accepted = ", ".join(sorted(_LOADERS))
        suffix = repr(path.suffix) if path.suffix else "(none)"
        raise PetriflowError(
            f"cannot read {str(path)!r}: unknown suffix {suffix}; petriflow reads {accepted} files"
        )
    if not path.is_file():
        raise PetriflowError(f"cannot read {str(path)!r}: no such file")
    return loader(path)
