"""PNML, the ISO/IEC 15909-2 exchange format, for place/transition nets.

:func:`read_pnml` and :func:`parse_pnml` read the ``ptnet`` type
(``http://www.pnml.org/version-2009/grammar/ptnet``), as the Model Checking Contest (MCC)
publishes its models: places, transitions, arcs, their ``<name>`` labels, initial markings
and inscriptions (arc weights).  Pages are flattened, nested or not; reference nodes
(``referencePlace``, ``referenceTransition``) stand for the node they refer to, through any
chain of references.  Graphics and tool-specific data of other tools are ignored.  Parallel
arcs between one place and one transition add up to one arc with their total weight (the
arc relation of a P/T net is a multiset).  Every error is a :class:`~petriflow.errors.PnmlError`
naming the file, the line and the element.

Names
-----
A petriflow name must be unique; a PNML ``id`` is unique in its document, a ``<name>`` label
need not be.  So a place or transition read from a foreign document is named by its ``id``,
and its label is dropped (in the MCC models label and id agree).  ``names="label"`` names
elements by their labels instead (falling back to the id where an element has none) and
refuses a document whose labels repeat.  The labels do not go into ``Place.element``: that
field names the dataflow-graph element a place was compiled from, and code that maps traces
back to graphs reads it as such.  The net is named by its ``<name>`` label, or its ``id``.

Read arcs and petriflow's own data
----------------------------------
P/T PNML has no read (test) arcs, and the contest's tools do not agree on an extension:
ITS-Tools' P/T net holds only the place-to-transition and transition-to-place flow matrices,
TAPAAL marks its inhibitor and transport arcs with a ``type`` attribute of its own on
``<arc>``, SNAKES wraps special arcs in elements of its own, Tina has test arcs only in its
``.net`` format.  What every P/T tool reads alike is a self-loop: an arc from the place
and an arc back of equal weight, which has the read arc's interleaving semantics (the MCC
model Raft-PT-02 here has 26 of them).
:func:`to_pnml` does the same: it writes every net as its P/T equivalent in standard arcs --
a transition that consumes ``c``, reads ``r`` and produces ``k`` tokens on one place gets an
arc of weight ``max(c, r)`` from the place and one of weight ``k + max(c, r) - c`` back --
so every PNML tool sees the behaviour petriflow sees.  What P/T PNML cannot hold goes into
one element under ``<net>``, its records in petriflow's own XML namespace
(:data:`PETRIFLOW_NAMESPACE`), so that a reader scanning the whole document for PNML places
and transitions finds only the real ones::

    <toolspecific tool="petriflow" version="2" xmlns:pf="urn:x-petriflow:pnml:2">
      <pf:net name="pipeline"/>
      <pf:place ref="p1" name="c/buf[⊥]" role="buffer" element="c" logical="c/buf" colour="⊥"/>
      <pf:transition ref="t1" name="k/ti" role="ti" element="k"/>
      <pf:read place="p1" transition="t1" weight="1" consume="0"/>
    </toolspecific>

``net`` gives the exact net name; ``place`` and ``transition`` give the exact name and the
optional ``role``, ``element``, ``logical``, ``colour`` and ``arg`` of the node whose ``id`` is
``ref`` (an absent attribute is ``None``); ``read`` says that the self-loop arcs between
``place`` and ``transition`` stand for a read arc of ``weight`` beside a consuming arc of
``consume`` tokens (``0``: none).  Ids are the petriflow names where those are plain ASCII
XML names, otherwise derived from them, so ``parse_pnml(to_pnml(net)) == net`` for every net.
Version 1 of this element, written by earlier petriflow releases, held the same records in
the PNML namespace; it is still read.
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Literal
from xml.parsers import expat

from petriflow.errors import ExportError, NetError, PnmlError
from petriflow.nets._net import Net, Place, Transition
from petriflow.nets.origin import arg_of

__all__ = ["PETRIFLOW_NAMESPACE", "PNML_NAMESPACE", "PTNET_TYPE", "parse_pnml", "read_pnml",
           "to_pnml", "write_pnml"]

#: The namespace of PNML documents (the 2009 grammar).
PNML_NAMESPACE = "http://www.pnml.org/version-2009/grammar/pnml"
#: The net type of place/transition nets, the only type petriflow reads.
PTNET_TYPE = "http://www.pnml.org/version-2009/grammar/ptnet"
#: The namespace of the records in petriflow's ``<toolspecific>`` element (version 2).
PETRIFLOW_NAMESPACE = "urn:x-petriflow:pnml:2"
_TOOL = "petriflow"
_TOOL_VERSION = "2"
#: Per version of petriflow's element, the namespace its records must be in (version 1
#: put them in the document's default namespace, whatever that was).
_TOOL_NAMESPACES: dict[str, str | None] = {"1": None, "2": PETRIFLOW_NAMESPACE}
_ATTRIBUTES = ("role", "element", "logical", "colour", "arg")
_NATURAL = re.compile(r"[0-9]+", re.ASCII)
#: The largest token count or arc weight read: the explorer counts tokens in signed 64-bit
#: integers, and a larger number would wrap, not be refused, deep inside a search.
MAX_COUNT = 2**63 - 1
_XML_ID = re.compile(r"[A-Za-z_][A-Za-z0-9_.-]*", re.ASCII)
_NOT_ID_CHAR = re.compile(r"[^A-Za-z0-9_.-]", re.ASCII)
# The characters XML 1.0 can carry at all (its production ``Char``).
_NOT_XML_CHAR_PATTERN = "[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]"


@functools.cache
def _not_xml_char() -> re.Pattern[str]:
    # Compiled when a document is first written: the class spans most of Unicode, and
    # compiling it costs milliseconds that reading a net does not need to pay.
    return re.compile(_NOT_XML_CHAR_PATTERN)


@dataclass(slots=True)
class _Element:
    tag: str
    attrib: dict[str, str]
    line: int
    namespace: str = ""
    children: list[_Element] = field(default_factory=list)
    chunks: list[str] = field(default_factory=list)

    def first(self, tag: str) -> _Element | None:
        return next((c for c in self.children if c.tag == tag), None)

    def text(self) -> str:
        return "".join(self.chunks)


def _local(name: str) -> str:
    # expat joins namespace and local name with the separator given to ParserCreate.
    return name.rpartition(" ")[2]


def _namespace(name: str) -> str:
    return name.rpartition(" ")[0]


def _parse_xml(data: str | bytes, file: str | None) -> _Element:
    parser = expat.ParserCreate(namespace_separator=" ")
    parser.buffer_text = True
    stack: list[_Element] = []
    roots: list[_Element] = []

    def start(name: str, attrib: dict[str, str]) -> None:
        element = _Element(_local(name), {_local(k): v for k, v in attrib.items()},
                           parser.CurrentLineNumber, _namespace(name))
        (stack[-1].children if stack else roots).append(element)
        stack.append(element)

    def end(name: str) -> None:
        stack.pop()

    def chars(data: str) -> None:
        if stack:
            stack[-1].chunks.append(data)

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = chars
    try:
        parser.Parse(data, True)
    except expat.ExpatError as error:
        message = expat.ErrorString(error.code)
        raise PnmlError(f"not well-formed XML: {message} (column {error.offset + 1})",
                        file=file, line=error.lineno) from None
    except (LookupError, ValueError) as error:
        # an encoding the XML declaration names that Python has no codec for, or whose
        # codec cannot decode the bytes
        raise PnmlError(f"cannot decode the document: {error}", file=file,
                        line=parser.CurrentLineNumber) from None
    return roots[0]


@dataclass(slots=True)
class _Node:
    kind: Literal["place", "transition"]
    element: _Element
    tokens: int = 0


class _Reader:
    """One document's net: ids, flattened pages, resolved references, arcs."""

    def __init__(self, root: _Element, file: str | None, names: str) -> None:
        self.file = file
        self.names = names
        self.ids: dict[str, _Element] = {}
        self.nodes: dict[str, _Node] = {}
        self.references: dict[str, _Element] = {}
        self.arcs: list[_Element] = []
        self.tool: _Element | None = None
        self.root = root

    def error(self, message: str, element: _Element, name: str | None = None) -> PnmlError:
        return PnmlError(message, file=self.file, line=element.line,
                         element=name if name is not None else element.attrib.get("id"))

    def id_of(self, element: _Element) -> str:
        ident = element.attrib.get("id")
        if not ident:
            raise self.error(f"<{element.tag}> has no id attribute; every PNML object needs one",
                             element, element.tag)
        seen = self.ids.get(ident)
        if seen is not None:
            raise self.error(f"id {ident!r} is used twice (first by <{seen.tag}> on line "
                             f"{seen.line}); PNML ids must be unique", element, ident)
        self.ids[ident] = element
        return ident

    def natural(self, element: _Element, label: str, what: str, minimum: int) -> int | None:
        holder = element.first(label)
        if holder is None:
            return None
        text = holder.first("text")
        owner = f"{element.tag} {element.attrib.get('id')!r}"
        if text is None:
            raise self.error(f"the <{label}> of {owner} has no <text>", holder,
                             element.attrib.get("id"))
        value = text.text().strip()
        number = _number(value, minimum)
        if number is None:
            raise self.error(f"the {what} of {owner} is {_shown(value)}; expected a whole "
                             f"number >= {minimum}{_LIMIT}", text, element.attrib.get("id"))
        return number

    def net(self) -> Net:
        root = self.root
        if root.tag != "pnml":
            raise self.error(f"the document's root is <{root.tag}>, not <pnml>", root, root.tag)
        nets = [c for c in root.children if c.tag == "net"]
        if not nets:
            raise self.error("the document has no <net>", root, "pnml")
        if len(nets) > 1:
            ids = ", ".join(repr(n.attrib.get("id")) for n in nets)
            raise self.error(f"the document holds {len(nets)} nets ({ids}); petriflow reads "
                             f"one net per document", nets[1])
        net = nets[0]
        ident = self.id_of(net)
        kind = net.attrib.get("type")
        if kind != PTNET_TYPE:
            raise self.error(f"net {ident!r} has type {kind!r}; petriflow reads P/T nets, "
                             f"type {PTNET_TYPE!r}", net)
        self.collect(net)
        for child in net.children:
            if child.tag == "toolspecific" and child.attrib.get("tool") == _TOOL:
                if self.tool is not None:
                    raise self.error(f"net {ident!r} has two <toolspecific tool={_TOOL!r}> "
                                     f"elements; petriflow writes one", child)
                self.tool = child
        return self.build(ident, _label(net) or ident)

    def collect(self, net: _Element) -> None:
        # Depth first through the pages, in document order, with a stack of its own: pages
        # may nest deeper than Python's recursion limit.
        pending = [iter(net.children)]
        while pending:
            child = next(pending[-1], None)
            if child is None:
                pending.pop()
            elif child.tag == "page":
                self.id_of(child)
                pending.append(iter(child.children))
            else:
                self.collect_node(child)

    def collect_node(self, child: _Element) -> None:
        if child.tag in ("place", "transition"):
            tokens = self.natural(child, "initialMarking", "initial marking", 0)
            if child.tag == "transition" and tokens is not None:
                raise self.error(f"transition {child.attrib.get('id')!r} has an initial "
                                 f"marking; only places hold tokens", child)
            node = _Node("place" if child.tag == "place" else "transition", child, tokens or 0)
            self.nodes[self.id_of(child)] = node
        elif child.tag in ("referencePlace", "referenceTransition"):
            self.references[self.id_of(child)] = child
        elif child.tag == "arc":
            self.id_of(child)
            self.arcs.append(child)

    def resolve(self, ident: str, user: _Element, role: str) -> tuple[str, _Node]:
        """The node that ``ident`` denotes, following references."""
        chain = [ident]
        while ident in self.references:
            ref = self.references[ident]
            target = ref.attrib.get("ref")
            if not target:
                raise self.error(f"<{ref.tag}> {ident!r} has no ref attribute", ref)
            if target in chain:
                raise self.error(f"references {' -> '.join([*chain, target])} form a cycle; "
                                 f"a reference must lead to a place or transition", ref)
            want = "place" if ref.tag == "referencePlace" else "transition"
            if target in self.references:
                other = self.references[target]
                if other.tag != ref.tag:
                    raise self.error(f"<{ref.tag}> {ident!r} refers to <{other.tag}> {target!r}; "
                                     f"expected a {want} or a reference to one", ref)
            else:
                node = self.nodes.get(target)
                if node is None:
                    raise self.error(f"<{ref.tag}> {ident!r} refers to {target!r}, which is no "
                                     f"place or transition of the net", ref)
                if node.kind != want:
                    raise self.error(f"<{ref.tag}> {ident!r} refers to {node.kind} {target!r}; "
                                     f"expected a {want}", ref)
            chain.append(target)
            ident = target
        node = self.nodes.get(ident)
        if node is None:
            raise self.error(f"arc {user.attrib.get('id')!r} has {role} {chain[0]!r}, which is "
                             f"no place, transition or reference node of the net", user)
        return ident, node

    def build(self, ident: str, label: str) -> Net:
        place_ids = [k for k, n in self.nodes.items() if n.kind == "place"]
        transition_ids = [k for k, n in self.nodes.items() if n.kind == "transition"]
        p_index = {k: i for i, k in enumerate(place_ids)}
        t_index = {k: i for i, k in enumerate(transition_ids)}
        pre: dict[tuple[int, int], int] = {}
        post: dict[tuple[int, int], int] = {}
        for arc in self.arcs:
            ends = []
            for role in ("source", "target"):
                end = arc.attrib.get(role)
                if not end:
                    raise self.error(f"arc {arc.attrib['id']!r} has no {role} attribute", arc)
                ends.append(self.resolve(end, arc, role))
            (source, s_node), (target, t_node) = ends
            if s_node.kind == t_node.kind:
                raise self.error(f"arc {arc.attrib['id']!r} joins {s_node.kind} {source!r} to "
                                 f"{t_node.kind} {target!r}; arcs join a place and a transition",
                                 arc)
            weight = self.natural(arc, "inscription", "inscription", 1)
            weight = 1 if weight is None else weight
            if s_node.kind == "place":
                key, weights = (t_index[target], p_index[source]), pre
            else:
                key, weights = (t_index[source], p_index[target]), post
            weights[key] = weights.get(key, 0) + weight
            if weights[key] > MAX_COUNT:
                raise self.error(f"the arcs from {source!r} to {target!r} weigh "
                                 f"{weights[key]} together; petriflow reads weights up to "
                                 f"{MAX_COUNT} (2**63 - 1)", arc)
        places = [Place(self.node_name(k)) for k in place_ids]
        transitions = [Transition(self.node_name(k)) for k in transition_ids]
        read: dict[tuple[int, int], int] = {}
        name = label
        if self.tool is not None:
            name = self.apply_tool(p_index, t_index, places, transitions, pre, post, read, name)
        self.check_unique(places, place_ids, "place")
        self.check_unique(transitions, transition_ids, "transition")

        def table(weights: dict[tuple[int, int], int]) -> tuple[tuple[tuple[int, int], ...], ...]:
            rows: list[list[tuple[int, int]]] = [[] for _ in transitions]
            for (t, p), w in sorted(weights.items()):
                rows[t].append((p, w))
            return tuple(tuple(r) for r in rows)

        initial = [self.nodes[k].tokens for k in place_ids]
        try:
            return Net(name, places, transitions, table(pre), table(post), table(read), initial)
        except NetError as error:
            raise PnmlError(str(error), file=self.file, element=ident) from None

    def node_name(self, ident: str) -> str:
        if self.names == "label":
            return _label(self.nodes[ident].element) or ident
        return ident

    def check_unique(self, nodes: Sequence[Place | Transition], ids: list[str],
                     kind: str) -> None:
        seen: dict[str, str] = {}
        for node, ident in zip(nodes, ids, strict=True):
            if node.name in seen:
                raise self.error(f"{kind}s {seen[node.name]!r} and {ident!r} are both named "
                                 f"{node.name!r}; petriflow names must be unique (read by id "
                                 f"with names='id')", self.nodes[ident].element, ident)
            seen[node.name] = ident

    def apply_tool(
        self,
        p_index: dict[str, int],
        t_index: dict[str, int],
        places: list[Place],
        transitions: list[Transition],
        pre: dict[tuple[int, int], int],
        post: dict[tuple[int, int], int],
        read: dict[tuple[int, int], int],
        name: str,
    ) -> str:
        tool = self.tool
        if tool is None:
            raise AssertionError("apply_tool needs a petriflow toolspecific element")
        version = tool.attrib.get("version")
        if version not in _TOOL_NAMESPACES:
            raise self.error(f"petriflow data of version {version!r} cannot be read; this "
                             f"petriflow reads versions "
                             f"{', '.join(map(repr, _TOOL_NAMESPACES))}", tool, _TOOL)
        namespace = _TOOL_NAMESPACES[version]
        described: set[tuple[str, str]] = set()
        for record in tool.children:
            if namespace is not None and record.namespace != namespace:
                raise self.error(f"petriflow data of version {version!r} has <{record.tag}> in "
                                 f"namespace {record.namespace or None!r}; its records are in "
                                 f"{namespace!r}", record, record.tag)
            if record.tag in ("place", "transition"):
                key = (record.tag, self.required(record, "ref"))
                if key in described:
                    raise self.error(f"petriflow data describes {key[0]} {key[1]!r} twice",
                                     record, key[1])
                described.add(key)
            if record.tag == "net":
                name = self.required(record, "name")
            elif record.tag in ("place", "transition"):
                ref = self.required(record, "ref")
                index = p_index if record.tag == "place" else t_index
                if ref not in index:
                    raise self.error(f"petriflow data for {record.tag} {ref!r}: the net has no "
                                     f"{record.tag} with that id", record, ref)
                values = [record.attrib.get(a) for a in _ATTRIBUTES]
                node_name = self.required(record, "name")
                role, element, logical, _, arg = values
                if arg is None and role is not None and element is not None \
                        and (logical or node_name).startswith(f"{element}/"):
                    # written before places and transitions carried ``arg``
                    values[-1] = arg_of(logical or node_name, element)
                if record.tag == "place":
                    places[index[ref]] = Place(node_name, *values)
                else:
                    transitions[index[ref]] = Transition(node_name, *values)
            elif record.tag == "read":
                self.apply_read(record, p_index, t_index, pre, post, read)
            else:
                raise self.error(f"petriflow data has an unknown element <{record.tag}>; "
                                 f"expected <net>, <place>, <transition> or <read>", record,
                                 record.tag)
        return name

    def required(self, record: _Element, attribute: str) -> str:
        value = record.attrib.get(attribute)
        if value is None:
            raise self.error(f"petriflow <{record.tag}> has no {attribute} attribute", record,
                             record.tag)
        return value

    def weight_of(self, record: _Element, attribute: str, minimum: int) -> int:
        value = self.required(record, attribute)
        number = _number(value, minimum)
        if number is None:
            raise self.error(f"petriflow <read> has {attribute}={_shown(value)}; expected a "
                             f"whole number >= {minimum}{_LIMIT}", record, record.tag)
        return number

    def apply_read(
        self,
        record: _Element,
        p_index: dict[str, int],
        t_index: dict[str, int],
        pre: dict[tuple[int, int], int],
        post: dict[tuple[int, int], int],
        read: dict[tuple[int, int], int],
    ) -> None:
        place, transition = self.required(record, "place"), self.required(record, "transition")
        if place not in p_index or transition not in t_index:
            raise self.error(f"petriflow <read> joins {place!r} and {transition!r}; expected a "
                             f"place id and a transition id", record, f"{place}->{transition}")
        weight = self.weight_of(record, "weight", 1)
        consume = self.weight_of(record, "consume", 0)
        key = (t_index[transition], p_index[place])
        need = max(weight, consume)
        loop = need - consume
        if key in read or pre.get(key, 0) != need or post.get(key, 0) < loop:
            raise self.error(f"petriflow <read> of {place!r} by {transition!r} (weight {weight}, "
                             f"consume {consume}) needs an arc of weight {need} from the place "
                             f"and one of weight >= {loop} back; the net has "
                             f"{pre.get(key, 0)} and {post.get(key, 0)}", record,
                             f"{place}->{transition}")
        read[key] = weight
        for weights, value in ((pre, consume), (post, post.get(key, 0) - loop)):
            if value:
                weights[key] = value
            else:
                weights.pop(key, None)


_LIMIT = f" and <= {MAX_COUNT} (2**63 - 1, the largest count petriflow represents)"


def _number(text: str, minimum: int) -> int | None:
    """``text`` as a whole number in ``minimum..MAX_COUNT``, or ``None``."""
    digits = text.lstrip("0")
    # checked before int(): Python refuses to convert strings of over 4300 digits
    if not _NATURAL.fullmatch(text) or len(digits) > len(str(MAX_COUNT)):
        return None
    number = int(digits or "0")
    return number if minimum <= number <= MAX_COUNT else None


def _shown(value: str) -> str:
    """``repr(value)``, shortened in the middle when long (a number of 5,000 digits)."""
    if len(value) <= 40:
        return repr(value)
    return f"{value[:16]!r}...{value[-8:]!r} ({len(value)} characters)"


def _label(element: _Element) -> str | None:
    name = element.first("name")
    text = name.first("text") if name is not None else None
    if text is None:
        return None
    return text.text().strip() or None


def parse_pnml(
    text: str | bytes, *, file: str | None = None, names: Literal["id", "label"] = "id"
) -> Net:
    """The P/T net a PNML document holds.

    Parameters
    ----------
    text : str or bytes
        The document (bytes are decoded as the XML declaration says).
    file : str, optional
        The file name error messages give.
    names : {"id", "label"}
        Name places and transitions by their PNML ``id`` (unique by the standard) or by
        their ``<name>`` label (refused when two labels agree).  Data that petriflow wrote
        in its ``<toolspecific>`` element overrides both.

    Raises
    ------
    PnmlError
        The document is not well-formed, not a P/T net, or breaks a rule of the format;
        the message gives file, line and element.

    Examples
    --------
    >>> net = parse_pnml('''<pnml><net id="n" type="http://www.pnml.org/version-2009/grammar/ptnet">
    ...   <page id="g"><place id="p"><initialMarking><text>2</text></initialMarking></place>
    ...   <transition id="t"/><arc id="a" source="p" target="t"/></page></net></pnml>''')
    >>> net, net.describe_marking(net.initial)
    (Net('n', places=1, transitions=1, arcs=1), {'p': 2})
    """
    if names not in ("id", "label"):
        raise PnmlError(f"names={names!r} is not a naming scheme; expected 'id' or 'label'",
                        file=file)
    return _Reader(_parse_xml(text, file), file, names).net()


def read_pnml(
    source: str | os.PathLike[str] | IO[bytes] | IO[str],
    *,
    names: Literal["id", "label"] = "id",
) -> Net:
    """The P/T net of a PNML file, given by path or as an open file; see :func:`parse_pnml`.

    >>> import io
    >>> read_pnml(io.StringIO('<pnml><net id="empty" type="http://www.pnml.org/'
    ...                       'version-2009/grammar/ptnet"/></pnml>'))
    Net('empty', places=0, transitions=0, arcs=0)
    """
    if isinstance(source, (str, os.PathLike)):
        with open(source, "rb") as handle:
            return parse_pnml(handle.read(), file=os.fspath(source), names=names)
    name = getattr(source, "name", None)
    return parse_pnml(source.read(), file=name if isinstance(name, str) else None, names=names)


# -- writing ---------------------------------------------------------------------------


def _checked(value: str, what: str) -> str:
    bad = _not_xml_char().search(value)
    if bad is not None:
        raise ExportError(f"{what} {value!r} holds the character {bad.group()!r}, which XML "
                          f"1.0 cannot carry; rename it")
    return value


def _attribute(value: str) -> str:
    # Tabs and line breaks are escaped: a parser would turn them into spaces otherwise.
    return (value.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;").replace("\t", "&#9;").replace("\n", "&#10;")
            .replace("\r", "&#13;"))


def _text(value: str) -> str:
    return value.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace(
        "\r", "&#13;")


class _Ids:
    """Unique XML ids: the name itself where it is one, else a derived one."""

    def __init__(self) -> None:
        self.used: set[str] = set()
        # Where the numbering of each base goes on, so that ids stay linear in number.
        self.next: dict[str, int] = {}

    def __call__(self, name: str) -> str:
        base = name if _XML_ID.fullmatch(name) else _NOT_ID_CHAR.sub("_", name)
        if not _XML_ID.fullmatch(base):
            base = f"_{base}"
        ident, n = base, self.next.get(base, 1)
        while ident in self.used:
            n += 1
            ident = f"{base}_{n}"
        self.next[base] = n
        self.used.add(ident)
        return ident


def _records(kind: str, ref: str, node: Place | Transition) -> str:
    attrs = [f'ref="{_attribute(ref)}"', f'name="{_attribute(node.name)}"']
    for a in _ATTRIBUTES:
        value = getattr(node, a)
        if value is not None:
            attrs.append(f'{a}="{_attribute(_checked(value, f"the {a} of {kind} {node.name!r}"))}"')
    return f"      <pf:{kind} {' '.join(attrs)}/>"


def _lines(net: Net) -> Iterator[str]:
    ids = _Ids()
    p_ids = [ids(_checked(p.name, "place name")) for p in net.places]
    t_ids = [ids(_checked(t.name, "transition name")) for t in net.transitions]
    net_id, page_id = ids(_checked(net.name, "net name") or "net"), ids("page")
    yield '<?xml version="1.0" encoding="utf-8"?>'
    yield f'<pnml xmlns="{PNML_NAMESPACE}">'
    yield f'  <net id="{net_id}" type="{PTNET_TYPE}">'
    yield f"    <name><text>{_text(net.name)}</text></name>"
    yield f'    <page id="{page_id}">'
    for i, place in enumerate(net.places):
        tokens = net.initial[i]
        marking = f"<initialMarking><text>{tokens}</text></initialMarking>" if tokens else ""
        yield (f'      <place id="{p_ids[i]}"><name><text>{_text(place.name)}</text></name>'
               f"{marking}</place>")
    for t, transition in enumerate(net.transitions):
        yield (f'      <transition id="{t_ids[t]}"><name><text>{_text(transition.name)}</text>'
               f"</name></transition>")
    reads: list[str] = []
    for t in range(len(net.transitions)):
        consume, produce, read = (dict(table[t]) for table in (net.pre, net.post, net.read))
        for p in sorted(consume.keys() | produce.keys() | read.keys()):
            c, k, r = consume.get(p, 0), produce.get(p, 0), read.get(p, 0)
            need = max(c, r)
            for source, target, weight in ((p_ids[p], t_ids[t], need),
                                           (t_ids[t], p_ids[p], k + need - c)):
                if weight:
                    inscription = (f"<inscription><text>{weight}</text></inscription>"
                                   if weight != 1 else "")
                    yield (f'      <arc id="{ids("arc")}" source="{source}" target="{target}">'
                           f"{inscription}</arc>")
            if r:
                reads.append(f'      <pf:read place="{p_ids[p]}" transition="{t_ids[t]}" '
                             f'weight="{r}" consume="{c}"/>')
    yield "    </page>"
    yield (f'    <toolspecific tool="{_TOOL}" version="{_TOOL_VERSION}" '
           f'xmlns:pf="{PETRIFLOW_NAMESPACE}">')
    yield f'      <pf:net name="{_attribute(net.name)}"/>'
    yield from (_records("place", i, p) for i, p in zip(p_ids, net.places, strict=True))
    yield from (_records("transition", i, t) for i, t in zip(t_ids, net.transitions, strict=True))
    yield from reads
    yield "    </toolspecific>"
    yield "  </net>"
    yield "</pnml>"


def to_pnml(net: Net) -> str:
    """The PNML document of ``net`` (a P/T net, petriflow's data in a ``toolspecific``).

    Read arcs are written as self-loops, so every PNML tool sees petriflow's semantics;
    ``parse_pnml(to_pnml(net)) == net``.  Raises :class:`~petriflow.errors.ExportError`
    when a name holds a character XML cannot carry.

    >>> net = Net.from_arcs(pre={"t": ["p"]}, read={"t": ["r"]}, initial={"p": 1, "r": 1})
    >>> parse_pnml(to_pnml(net)) == net
    True
    >>> len(parse_pnml(to_pnml(net), names="label").read[0])  # petriflow data wins
    1
    """
    return "\n".join(_lines(net)) + "\n"


def write_pnml(net: Net, path: str | os.PathLike[str]) -> None:
    """Write :func:`to_pnml` of ``net`` to ``path`` (UTF-8).

    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     target = pathlib.Path(tmp, "toggle.pnml")
    ...     write_pnml(Net.from_arcs(pre={"t": ["p"]}, post={"t": ["q"]}), target)
    ...     read_pnml(target)
    Net('net', places=2, transitions=1, arcs=2)
    """
    Path(path).write_text(to_pnml(net), encoding="utf-8")
