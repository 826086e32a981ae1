"""The proxy's side of the device protocol over Zenoh (and an in-memory one for tests).

:class:`ZenohLink` queries the device's INFO, subscribes its SAMPLEs (stamped
with the local clock on arrival), watches its bridge's liveliness token,
publishes COMMANDs, and listens on the run's e-stop key (the master's e-stop
listener: ``on_estop(message)``, set by the proxy, trips the supervisor).
"""

from __future__ import annotations

import time

import zenoh

from ..bus import keys
from ..bus.estop import estop_text
from ..errors import UserError
from .clock import MonotonicClock
from .protocol import DeviceInfo, decode_info
from .samples import SampleBuffer


class DeviceNotFound(UserError):
    """No bridge for that device answered within the connect timeout."""


def query_info(session: zenoh.Session, run: str, device: str, timeout: float,
               alive_check=None) -> DeviceInfo:
    """The INFO of ``device`` in ``run``, retried until ``timeout`` s; DeviceNotFound if none."""
    key = keys.device_key(run, device, "info")
    deadline = time.monotonic() + timeout
    while True:
        for reply in session.get(key, timeout=min(1.0, max(0.05, deadline - time.monotonic()))):
            if reply.ok is not None:
                return decode_info(reply.ok.payload.to_bytes(), f"device '{device}' INFO")
        if alive_check is not None:
            alive_check()
        if time.monotonic() >= deadline:
            raise DeviceNotFound(f"no device '{device}' in run '{run}' answered on {key} within "
                                 f"{timeout:g} s (start it with `cosim device CONFIG --run {run}`)")
        time.sleep(0.05)


class ZenohLink:
    """The master's link to one device bridge on ``session``."""

    def __init__(self, session: zenoh.Session, run: str, device: str, clock=None,
                 connect_timeout: float = 20.0, on_free=None, alive_check=None):
        self.session, self.run, self.device = session, run, device
        self.clock = clock or MonotonicClock()
        self.on_free = on_free
        self.on_estop = None
        self.alive = True
        self.lost_reason: str | None = None
        self.info = query_info(session, run, device, connect_timeout, alive_check)
        if self.info.name != device:
            raise UserError(f"the bridge answering for device '{device}' calls itself "
                            f"'{self.info.name}'")
        self.samples = SampleBuffer(len(self.info.outputs), self.info.output_schema)
        key = lambda ch: keys.device_key(run, device, ch)  # noqa: E731
        now, deliver = self.clock.now_ns, self.samples.deliver
        self._pub = session.declare_publisher(key("command"), express=True)
        self._seen_alive = False
        self._subs = [
            session.declare_subscriber(key("sample"),
                                       lambda s: deliver(s.payload.to_bytes(), now())),
            session.declare_subscriber(keys.estop_key(run), self._estop),
            session.liveliness().declare_subscriber(key("alive"), self._alive, history=True),
        ]
        self._closed = False

    def _alive(self, sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:
            self._seen_alive = True
        else:
            self.lost_reason = "its bridge disappeared (liveliness token dropped)"
            self.alive = False

    def _estop(self, sample: zenoh.Sample) -> None:
        if self.on_estop is not None:
            self.on_estop(estop_text(sample))

    def send(self, data: bytes) -> None:
        if not self._closed:
            self._pub.put(data)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            for s in self._subs:
                s.undeclare()
            self._pub.undeclare()
        except Exception:  # noqa: BLE001 - the session may be closing
            pass
        if self.on_free is not None:
            on_free, self.on_free = self.on_free, None
            on_free()


class MemoryLink:
    """A link without a bus: ``deliver(data)`` plays the device; ``sent`` keeps the commands."""

    def __init__(self, info: DeviceInfo, clock):
        self.info, self.clock = info, clock
        self.samples = SampleBuffer(len(info.outputs), info.output_schema)
        self.alive, self.lost_reason, self.on_estop = True, None, None
        self.sent: list[bytes] = []
        self.closed = False

    def deliver(self, data: bytes) -> None:
        self.samples.deliver(data, self.clock.now_ns())

    def send(self, data: bytes) -> None:
        self.sent.append(data)

    def close(self) -> None:
        self.closed = True
