"""The proxy's view of a device's sample stream: latest samples, gaps, duplicates, garbage.

:meth:`SampleBuffer.deliver` is called for every SAMPLE that arrives (on a
Zenoh thread) with its local receive time; the proxy takes a consistent
:meth:`snapshot` once per macro step. Sequence numbers are the device's: a
jump of k > 1 counts k - 1 gaps (samples lost), a number not above the last
one counts a duplicate (and is not used). ``ack_recv_ns`` is when the latest
sample's ``ack`` first arrived (the first sample acknowledging that command).
"""

from __future__ import annotations

import threading
from typing import NamedTuple

from ..bus.codec import SAMPLE, CodecError
from .protocol import check_message


class Sample(NamedTuple):
    seq: int
    t_ns: int            # device clock, ns
    recv_ns: int         # local clock when it arrived, ns
    ack: int             # seq of the last command the device applied
    flags: int
    values: tuple


class Snapshot(NamedTuple):
    last: Sample | None
    previous: Sample | None
    received: int
    gaps: int
    duplicates: int
    garbage: int
    error: str | None    # the last garbage message's problem
    ack_recv_ns: int | None = None   # local clock when last.ack first arrived, ns


class SampleBuffer:
    """Thread-safe bookkeeping of one device's samples (``count`` outputs, ``schema``)."""

    def __init__(self, count: int, schema: int):
        self.count, self.schema = count, schema
        self._lock = threading.Lock()
        self._last: Sample | None = None
        self._prev: Sample | None = None
        self._received = self._gaps = self._dups = self._garbage = 0
        self._error: str | None = None
        self._ack_ns: int | None = None
        self.notify = None      # optional callable(sample), after a new sample is stored

    def deliver(self, data: bytes, recv_ns: int) -> None:
        try:
            m = check_message(data, SAMPLE, self.count, self.schema)
        except CodecError as e:
            with self._lock:
                self._garbage += 1
                self._error = str(e)
            return
        s = Sample(m.seq, m.t_ns, recv_ns, m.dt_ns, m.flags, m.values)
        with self._lock:
            last = self._last
            if last is not None and s.seq <= last.seq:
                self._dups += 1
                return
            if last is not None and s.seq > last.seq + 1:
                self._gaps += s.seq - last.seq - 1
            if last is None or s.ack != last.ack:
                self._ack_ns = recv_ns
            self._prev, self._last = last, s
            self._received += 1
        if self.notify is not None:
            self.notify(s)

    def snapshot(self) -> Snapshot:
        with self._lock:
            return Snapshot(self._last, self._prev, self._received, self._gaps, self._dups,
                            self._garbage, self._error, self._ack_ns)
