"""The parts' token game without dora: Shares joined by in-memory links play the one net."""

from __future__ import annotations

import random
from collections import deque
from pathlib import Path

import numpy as np
import pytest

from petriflow.compile import compile_graph
from petriflow.deploy import join_records, partition
from petriflow.deploy._part import Share
from petriflow.errors import PartError, ReplayError
from petriflow.graph import load_graph_file
from petriflow.runtime import Record, Segment, replay

HERE = Path(__file__).resolve().parent


def _play(parts, rounds=400, seed=1):
    """Run every part's Share in turn, moving tokens through FIFO links as dora would."""
    graph = load_graph_file(HERE / "chain_graph.py").graph()
    split = partition(graph, parts)
    wires: deque = deque()
    shares = {p: Share(graph, split, p, lambda link, i, v: wires.append((link, i, v)))
              for p in parts}
    rng = random.Random(seed)
    for _ in range(rounds):
        part = rng.choice(list(parts))
        shares[part].rt.run(steps=rng.randint(1, 8))
        while wires and rng.random() < 0.7:
            link, i, value = wires.popleft()
            shares[link.target].receive(link.id, i, value)
    return graph, split, shares


def test_the_parts_records_join_into_a_run_of_the_one_net():
    parts = {"a": ["source"], "b": ["double", "as_array"], "c": ["sink"]}
    graph, split, shares = _play(parts)
    net = compile_graph(graph, colours=True)
    joined = join_records(net, {p: s.rt.record for p, s in shares.items()})
    assert len(joined.firings) == sum(s.rt.steps for s in shares.values()) > 100
    replay(net, joined)
    # each part fired only its own transitions
    for p, share in shares.items():
        assert {split.transition_part[net.transition_index[t]]
                for t in share.rt.record.firings} == {p}


def test_a_message_crosses_with_its_value():
    parts = {"a": ["source", "double"], "b": ["as_array", "sink"]}
    graph = load_graph_file(HERE / "chain_graph.py").graph()
    split = partition(graph, parts)
    sent = []
    share = Share(graph, split, "a", lambda link, i, v: sent.append((link.id, i, v)))
    share.rt.run(steps=50)
    assert sent == [(split.links[0].id, 0, 0)]  # double(0) crosses, then a waits
    b = Share(graph, split, "b", lambda *a: None)
    with pytest.raises(PartError, match=r"delivered a str .* takes int"):
        b.receive(split.links[0].id, 0, "not an int")


def test_records_that_do_not_interleave_are_refused():
    graph = load_graph_file(HERE / "chain_graph.py").graph()
    net = compile_graph(graph, colours=True)
    # the sink's part claims to have taken a message that was never sent
    bad = {"a": Record((Segment(net.name, ()),)),
           "c": Record((Segment(net.name, ("as_array.out->sink.x/o[B]",)),))}
    with pytest.raises(ReplayError, match="stuck: 'c' at its firing 0"):
        join_records(net, bad)


def test_arrays_cross_without_a_copy_and_classes_must_be_declared():
    from petriflow.deploy import decode, encode

    class Secret:
        pass

    array = np.arange(12, dtype=np.float32).reshape(3, 4)
    total, pieces = encode({"scan": array, "n": (1, 2.5, None, b"raw")}, {})
    buf = bytearray(total)
    for at, piece in pieces:
        buf[at:at + piece.nbytes] = piece
    view = memoryview(buf)
    out = decode(view, {})
    assert out["n"] == (1, 2.5, None, b"raw")
    assert np.array_equal(out["scan"], array) and out["scan"].dtype == np.float32
    assert np.shares_memory(out["scan"], np.frombuffer(buf, np.uint8))
    with pytest.raises(Exception, match="no port of the graph declares"):
        encode(Secret(), {})
    total, pieces = encode(Secret(), {Secret.__qualname__: Secret})
    buf = bytearray(total)
    for at, piece in pieces:
        buf[at:at + piece.nbytes] = piece
    with pytest.raises(Exception, match="no port of the graph declares"):
        decode(memoryview(buf), {})



def test_a_message_of_scalars_is_its_header_alone_and_a_broken_one_is_refused():
    from petriflow.deploy import decode, encode
    from petriflow.errors import RunError

    for value in (12345, -7, 1 << 63, -(1 << 63), 2.5, float("inf"), True, None, "für",
                  [1, "x", None], {"$not": 1}, np.int64(3)):
        total, pieces = encode(value, {})
        assert len(pieces) == 1 and total == pieces[0][1].nbytes
        out = decode(pieces[0][1], {})
        assert out == value and type(out) is type(value)
    # an int64 or a float is 13 bytes, no JSON; a bool or a wider int is JSON
    assert [encode(v, {})[0] for v in (-(1 << 63), 2.5, True, 1 << 63)] == [13, 13, 8, 23]
    nan = decode(encode(float("nan"), {})[1][0][1], {})
    assert nan != nan
    head = bytearray(encode("abc", {})[1][0][1])
    number = bytearray(encode(7, {})[1][0][1])
    for broken in (head[:-2], head[:2], head[:4] + b"\xff\xfe\"", b"", number[:-1],
                   number[:4], number[:4] + b"x" + number[5:], number + b"\0"):
        with pytest.raises(RunError, match="does not parse"):
            decode(memoryview(bytes(broken)), {})


def test_a_part_builds_only_its_own_nodes():
    graph = load_graph_file(HERE / "chain_graph.py").graph()
    split = partition(graph, {"a": ["source", "double"], "b": ["as_array", "sink"]})
    share = Share(graph, split, "b", lambda *a: None)
    assert "another part" in repr(share.rt.node("source"))
    assert type(share.rt.node("sink")).__name__ == "Sink"
