"""Join the records of a deployment's parts into one firing sequence of the net.

Each part fires only its own transitions, and a place is taken by one part only, so
another part's firing can add tokens to a part's places but never take them: a part's next
firing that is enabled stays enabled whatever the others fire.  Interleaving the parts'
sequences greedily (the next firing of any part whose firing is enabled) therefore finds
an interleaving whenever one exists, and every interleaving it finds is a firing sequence
of the net from its initial marking; when none is enabled the records are no run of the
net, and the join says which part's firing is stuck.
"""

from __future__ import annotations

from collections.abc import Mapping

from petriflow.errors import ReplayError
from petriflow.nets import Net
from petriflow.runtime import Record, Segment

__all__ = ["join_records"]


def join_records(net: Net, records: Mapping[str, Record]) -> Record:
    """One record of ``net``: the parts' ``records`` (``{part: record}``) interleaved.

    Raises :class:`~petriflow.errors.ReplayError` naming the part and its firing when the
    records cannot interleave (a part fired what no part's tokens enabled).

    >>> net = Net.from_arcs(pre={"a": ["p"], "b": ["q"]}, post={"a": ["q"], "b": ["p"]},
    ...                     initial={"p": 1}, name="n")
    >>> join_records(net, {"x": Record((Segment("n", ("a", "a")),)),
    ...                    "y": Record((Segment("n", ("b",)),))}).firings
    ('a', 'b', 'a')
    """
    seqs: dict[str, tuple[str, ...]] = {}
    for part, record in records.items():
        if len(record.segments) != 1 or record.segments[0].net != net.name:
            raise ReplayError(f"the record of part {part!r} is not one segment of net "
                              f"{net.name!r}", file=record.source)
        seqs[part] = record.segments[0].firings
        for name in seqs[part]:
            if name not in net.transition_index:
                raise ReplayError(f"part {part!r} fired {name!r}, which net {net.name!r} "
                                  f"lacks", transition=name, file=record.source)
    # the token game of nets.fire on a list of counts: a Marking checked at every firing
    # would cost the whole marking per firing, and the joined record is replayed anyway
    index = net.transition_index
    ids = {part: [index[name] for name in seq] for part, seq in seqs.items()}
    pre, read, post = net.pre, net.read, net.post
    counts = list(net.initial)

    def enabled(t: int) -> bool:
        return all(counts[p] >= w for p, w in pre[t]) and \
            all(counts[p] >= w for p, w in read[t])

    at = dict.fromkeys(seqs, 0)
    joined: list[str] = []
    total = sum(len(s) for s in seqs.values())
    while len(joined) < total:
        moved = False
        for part, seq in ids.items():
            i = at[part]
            while i < len(seq) and enabled(t := seq[i]):
                for p, w in pre[t]:
                    counts[p] -= w
                for p, w in post[t]:
                    counts[p] += w
                joined.append(seqs[part][i])
                i += 1
                moved = True
            at[part] = i
        if not moved:
            stuck = ", ".join(f"{p!r} at its firing {at[p]} ({seqs[p][at[p]]})"
                              for p in seqs if at[p] < len(seqs[p]))
            raise ReplayError(f"the parts' records do not interleave into a run of net "
                              f"{net.name!r} after {len(joined)} firings: no part can go on "
                              f"(stuck: {stuck})", step=len(joined))
    return Record((Segment(net.name, tuple(joined)),))
