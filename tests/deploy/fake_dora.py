"""An in-memory stand-in for dora, for the part runner's tests without dora processes."""

from __future__ import annotations

import queue

import numpy as np


class Value:
    """A received payload, as dora hands it over (an Arrow array in the real thing)."""

    def __init__(self, data: bytes) -> None:
        self.array = np.frombuffer(data, np.uint8) if data else np.zeros(0, np.uint8)

    def __len__(self) -> int:
        return len(self.array)

    def to_numpy(self, zero_copy_only: bool = True) -> np.ndarray:
        return self.array


class Bus:
    """In-memory dora for any number of parts: a link's output goes to the part the
    partition says takes it, ``ctl`` to every other part (as ``ctl_<part>``)."""

    def __init__(self, split) -> None:
        self.queues = {p: queue.Queue() for p in split.parts}
        self.target = {k.id: k.target for k in split.links}

    def node(self, part: str) -> BusNode:
        return BusNode(self, part)


class BusNode:
    def __init__(self, bus: Bus, part: str) -> None:
        self.bus, self.part, self.events = bus, part, bus.queues[part]

    def next(self, timeout=None):
        try:
            return self.events.get(timeout=timeout)
        except queue.Empty:
            return None

    def drain(self):
        out = []
        while not self.events.empty():
            out.append(self.events.get_nowait())
        return out

    def send_output(self, output, data, metadata=None):
        event = {"type": "INPUT", "value": Value(bytes(data)), "metadata": metadata or {}}
        if output == "ctl":
            for p, q in self.bus.queues.items():
                if p != self.part:
                    q.put({**event, "id": f"ctl_{self.part}"})
        else:
            self.bus.queues[self.bus.target[output]].put({**event, "id": output})
