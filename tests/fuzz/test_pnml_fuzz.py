"""Garbled PNML is read or refused by a PnmlError naming the file (petriflow/nets/pnml.py)."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings

from petriflow.errors import PnmlError
from petriflow.nets import Net
from petriflow.nets.pnml import parse_pnml
from tests.fuzz.strategies import examples, pnml_documents, record


def pnml_outcome(data: bytes) -> str:
    """What reading ``data`` gives: a net, a clear refusal, or a failure."""
    try:
        net = parse_pnml(data, file="fuzz.pnml")
    except PnmlError as error:
        message = str(error)
        if "\n" in message or not message.startswith("fuzz.pnml") or len(message) > 600:
            return "bad message"
        return "refused"
    except BaseException as error:
        return f"crash: {type(error).__name__}"
    return "ok" if isinstance(net, Net) else "crash: not a net"


@settings(max_examples=examples(80), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(pnml_documents)
def test_garbled_pnml_is_read_or_refused_in_one_line(data: bytes) -> None:
    record("pnml", pnml_outcome(data), data)
