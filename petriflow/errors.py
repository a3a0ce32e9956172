"""The one error tree of petriflow.

Every error petriflow raises on bad input derives from :class:`PetriflowError` and
also from the builtin it stands for, so ``except ValueError`` keeps working for callers
who do not know petriflow.  Each class keeps the offending element on attributes
(``.node``, ``.port``, ``.place`` ...) and its message names the element, the rule and,
where there is a short list of them, the valid alternatives.

Warnings have a root of their own, :class:`PetriflowWarning`: something valid that
deserves a look (``warnings.simplefilter("error", PetriflowWarning)`` makes them errors).

Broken *internal* invariants are not part of this tree: they raise ``AssertionError``
explicitly (never a bare ``assert``, which ``python -O`` removes).
"""

from __future__ import annotations

__all__ = [
    "CheckError",
    "CompileError",
    "ContractError",
    "DeployError",
    "ExportError",
    "FiringError",
    "GeometryError",
    "GraphError",
    "GraphFileError",
    "GraphWarning",
    "NetError",
    "NodeError",
    "ParameterError",
    "PartError",
    "PetriflowError",
    "PetriflowWarning",
    "PnmlError",
    "RecordError",
    "ReplayError",
    "RunError",
    "SimError",
]


class PetriflowError(Exception):
    """Root of every error petriflow raises on bad input or a failed run."""


class NetError(PetriflowError, ValueError):
    """A Petri net is malformed: a duplicate name, an arc to an unknown element, a bad weight.

    ``element`` names the place, transition or arc at fault (or is ``None``).
    """

    def __init__(self, message: str, *, element: str | None = None) -> None:
        super().__init__(message)
        self.element = element


class FiringError(NetError):
    """A transition was fired in a marking that does not enable it.

    ``transition`` is the transition's name, ``place`` the first input place (consumed or
    read) that lacks tokens.
    """

    def __init__(self, message: str, *, transition: str, place: str | None = None) -> None:
        super().__init__(message, element=transition)
        self.transition = transition
        self.place = place


class PnmlError(PetriflowError, ValueError):
    """A PNML document cannot be read: ``file``, ``line`` and ``element`` say where."""

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        line: int | None = None,
        element: str | None = None,
    ) -> None:
        where = ":".join(str(x) for x in (file, line) if x is not None)
        super().__init__(f"{where}: {message}" if where else message)
        self.file = file
        self.line = line
        self.element = element


class ExportError(PetriflowError, ValueError):
    """A net cannot be written in the requested format (e.g. Promela needs bounded counts)."""


class GraphError(PetriflowError, ValueError):
    """A dataflow graph breaks a rule of SEMANTICS.md section 5.

    ``node``, ``port`` and ``rule`` name the element and the rule it breaks.
    """

    def __init__(
        self,
        message: str,
        *,
        node: str | None = None,
        port: str | None = None,
        rule: str | None = None,
    ) -> None:
        super().__init__(message)
        self.node = node
        self.port = port
        self.rule = rule


class PetriflowWarning(Warning):
    """Root of every warning petriflow emits."""


class GraphWarning(PetriflowWarning, UserWarning):
    """A valid graph whose wiring can deadlock by its contracts alone (SEMANTICS.md
    section 5); ``connection`` names the connection, ``node`` and ``port`` its target."""

    def __init__(self, message: str, *, connection: str | None = None,
                 node: str | None = None, port: str | None = None) -> None:
        super().__init__(message)
        self.connection = connection
        self.node = node
        self.port = port


class GraphFileError(PetriflowError, ValueError):
    """A graph file (``graph.py``) fails to import or defines no graph; ``file`` names it.

    ``element`` names what failed (``"import"``, a factory ``"name()"``, a module-level
    name) or is ``None``; ``source_traceback`` is the file's own exception as Python
    prints it, with the file's frames only (``None`` when no code of the file raised).
    """

    def __init__(self, message: str, *, file: str | None = None, element: str | None = None,
                 source_traceback: str | None = None) -> None:
        super().__init__(message)
        self.file = file
        self.element = element
        self.source_traceback = source_traceback


class CompileError(PetriflowError, ValueError):
    """A valid graph cannot be compiled at the requested level (``node``/``port`` at fault)."""

    def __init__(
        self, message: str, *, node: str | None = None, port: str | None = None
    ) -> None:
        super().__init__(message)
        self.node = node
        self.port = port


class CheckError(PetriflowError, ValueError):
    """A check was asked for something it cannot decide (an unknown property, a bad budget)."""


class RecordError(PetriflowError, ValueError):
    """A run record cannot be used: its file is not a record (not UTF-8, not JSON, nested
    too deeply, a key missing or of the wrong type, no segments), or it is not a run of
    the nets it is replayed against.

    ``file`` names the file the record was read from (``None`` for a record made in
    Python) and ``element`` the part at fault, as a path into the JSON document
    (``segments[1].firings[7]``; ``None`` for the document as a whole).
    """

    def __init__(
        self, message: str, *, file: str | None = None, element: str | None = None
    ) -> None:
        super().__init__(f"{file}: {message}" if file is not None else message)
        self.file = file
        self.element = element


class ReplayError(RecordError):
    """A recorded run is not a firing sequence of its net: ``step`` (counted over the whole
    record) and ``transition`` say where, ``element`` names the segment or firing.
    """

    def __init__(
        self,
        message: str,
        *,
        step: int | None = None,
        transition: str | None = None,
        file: str | None = None,
        element: str | None = None,
    ) -> None:
        super().__init__(message, file=file, element=element)
        self.step = step
        self.transition = transition


class RunError(PetriflowError, RuntimeError):
    """The runtime cannot run a graph (stopped, misconfigured, or a node failed)."""

    def __init__(self, message: str, *, node: str | None = None) -> None:
        super().__init__(message)
        self.node = node


class NodeError(RunError):
    """Node code raised; ``node`` names the node and ``__cause__`` holds the original error."""


class ContractError(RunError):
    """A node broke its declared contract: ``node`` and ``port`` name where."""

    def __init__(self, message: str, *, node: str | None = None, port: str | None = None) -> None:
        super().__init__(message, node=node)
        self.port = port


class ParameterError(PetriflowError, ValueError):
    """An algorithm of the node library got an argument it cannot use (a wrong shape, a
    negative threshold, a cell outside the grid); ``parameter`` names the argument.
    """

    def __init__(self, message: str, *, parameter: str | None = None) -> None:
        super().__init__(message)
        self.parameter = parameter


class GeometryError(PetriflowError, ValueError):
    """A geometry value was given bad input (a coordinate that is not a finite number)."""


class SimError(PetriflowError, ValueError):
    """The simulated world was given bad input (a bad shape, limit, rate or name).

    ``element`` names the world element, robot or sensor at fault (or is ``None``).
    """

    def __init__(self, message: str, *, element: str | None = None) -> None:
        super().__init__(message)
        self.element = element


class DeployError(PetriflowError, ValueError):
    """A graph cannot be deployed as given: a parts map that misses, repeats or invents a
    node, a split that would cut through a place or put a mission's simulation in two
    parts, or an option that cannot hold across parts.  ``node``, ``part``, ``place`` and
    ``option`` name the element at fault (or are ``None``)."""

    def __init__(self, message: str, *, node: str | None = None, part: str | None = None,
                 place: str | None = None, option: str | None = None) -> None:
        super().__init__(message)
        self.node = node
        self.part = part
        self.place = place
        self.option = option


class PartError(RunError):
    """A deployed part failed, or another part it waits for died or stopped answering:
    ``part`` names the part at fault and ``connection`` the connection it was waited on
    (or is ``None``)."""

    def __init__(self, message: str, *, part: str | None = None,
                 connection: str | None = None) -> None:
        super().__init__(message)
        self.part = part
        self.connection = connection
