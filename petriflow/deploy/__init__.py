"""Deployment of a proved graph as a dora-rs dataflow: one dora node per part, each playing
its share of the one compiled net.

:func:`partition` splits the net (every place taken by exactly one part; a connection
between parts carries its buffer's token forward and its notification back),
:func:`dataflow_yaml` writes the dora dataflow, :func:`run_part` is what each dora node
runs, and :func:`join_records` interleaves the parts' records into one firing sequence of
the net that :func:`petriflow.runtime.replay` checks.  A mission's simulation lives in one
part, which ends the run for all when the mission ends; the parts run on the wall clock
(:mod:`petriflow.deploy._mission`).
"""

from petriflow.deploy._codec import decode, encode, message_types
from petriflow.deploy._dataflow import dataflow_yaml
from petriflow.deploy._join import join_records
from petriflow.deploy._partition import Link, Partition, load_parts, partition, parts_template

__all__ = [
    "Link",
    "Partition",
    "dataflow_yaml",
    "decode",
    "encode",
    "join_records",
    "load_parts",
    "message_types",
    "partition",
    "parts_template",
]
