"""Figure 3.17 of the dissertation: execution pruning forced on a node that has siblings.

``split`` sends a message or ``⊥`` to ``relay`` and always a message to ``join``, which
joins the two streams again.  The pruning analysis (section 3.3.7) forbids ``relay`` to
drop a ``⊥``: a node down-stream of it (``join``) also takes the other stream, so
``relay`` *has siblings*.  As written the graph is deadlock-free::

    petriflow check examples/figure_3_17.py

Forcing pruning on ``relay`` anyway shows why the rule exists: ``relay`` drops the ``⊥``
and notifies at once, ``join`` waits forever for the message on ``relay.out->join.x``
that never comes, and everything up-stream waits for ``join``'s notification::

    petriflow check examples/figure_3_17.py --prune relay
"""

from petriflow import Graph, Input, Node, Output, node


@node
def camera() -> int:
    """Publish a frame."""
    return 0


class Split(Node):
    """Hand a frame to two streams; the first may carry ``⊥`` (nothing found)."""

    x = Input(int)
    a = Output(int, emits="maybe")
    b = Output(int)

    def process(self, x):
        return x, x


@node
def relay(x: int) -> int:
    """Pass the first stream on."""
    return x


@node
def join(x: int, y: int) -> None:
    """Join the two streams again."""


graph = Graph("figure_3_17")
root, split = graph.add(camera, "camera"), graph.add(Split, "split")
r, j = graph.add(relay, "relay"), graph.add(join, "join")
graph.connect(root.out, split.x)
graph.connect(split.a, r.x)
graph.connect(r.out, j.x)
graph.connect(split.b, j.y)
