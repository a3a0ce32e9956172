"""What node code calls on ``self`` while it runs, answered for the runtime.

The :class:`~petriflow.runtime._handlers.Context` a node object holds forwards
``trigger``, ``publish`` and ``is_active`` here.  A call that breaks the node's contract
raises :class:`~petriflow.errors.ContractError` and is kept (:meth:`NodeCalls._breach`) so
that node code catching the error cannot hide it.  Parameters change as a whole dict, so a
handler reading ``self.params`` sees one consistent set.
"""

from __future__ import annotations

from typing import Any

from petriflow.errors import ContractError, RunError
from petriflow.runtime._contract import check_trigger
from petriflow.runtime._handlers import Live
from petriflow.runtime._iterate import Iterating
from petriflow.runtime._text import describe

__all__ = ["NodeCalls"]


class NodeCalls(Iterating):
    """The node API's calls into the runtime (see the module)."""

    def _caller(self, k: str) -> Live:
        live = self._live.get(k)
        if live is None:
            raise RunError(f"node {k!r} is no longer in graph {self.graph.name!r}: it was "
                           f"removed by a change", node=k)
        return live

    def _breach(self, live: Live, error: ContractError) -> None:
        """Keep a breach of node code, so that code catching the raised error cannot hide
        it: the running handler's breach ends its run; one outside any handler (from a
        thread of the node's own) reaches the token game through the inbox."""
        job = live.job
        if job is not None and job.running:
            if job.breach is None:
                job.breach = error
            return
        with self._wake:
            self._inbox.append(("breach", live.plan.id, error))
            self._wake.notify_all()

    def _trigger(self, k: str, event: str, value: Any = None) -> None:
        live = self._caller(k)
        try:
            check_trigger(live, event, value)
        except ContractError as error:
            self._breach(live, error)
            raise
        if live.job is None:
            raise AssertionError(f"node {k!r} triggered without a job")
        live.job.events += ((event, value),)

    def _publish(self, k: str, port: str, value: Any) -> None:
        live = self._caller(k)
        job = live.job
        outputs = [o.name for o in live.data_outputs]
        error = None
        if not isinstance(port, str) or port not in outputs:
            error = ContractError(f"node {k!r} has no output {describe(port)}; its outputs "
                                  f"are: {', '.join(outputs) or 'none'}", node=k,
                                  port=port if isinstance(port, str) else describe(port))
        elif job is None or job.handler != "process" or not job.running:
            error = ContractError(f"node {k!r} published on {port!r} outside process",
                                  node=k, port=port)
        if error is not None:
            self._breach(live, error)
            raise error
        if job is None:
            raise AssertionError(f"node {k!r} published without a job")
        if job.published is None:
            job.published = {}
        job.published[port] = value

    def _is_active(self, k: str) -> bool:
        activity = self._plan.nodes[k].activity
        return activity is not None and bool(self._marks[activity[0]])

    def _set_param(self, live: Live, name: str, value: Any) -> None:
        with self._param_lock:
            # a new dict, so that a handler reading self.params sees one consistent set
            live.obj.params = {**live.obj.params, name: value}
