"""The run's e-stop on the bus: send it (``cosim estop``, the browser page) and obey it.

Any put on ``cosim/v1/<run>/estop`` sends every device bridge and master of the run
to its safe state. :func:`send_estop` is the one sender; :class:`EstopListener` is
the observer that makes a master without a device (``cosim run --telemetry``/``--ui``)
obey it too: it trips the run's supervisor (source and kind ``estop``), so the run
stops at the next macro step in its safe state (exit 5, the fault in ``faults.jsonl``).
"""

from __future__ import annotations

import getpass
import os
import socket
import time

import zenoh

from . import codec, keys


def operator() -> str:
    """``user@host pid N``: who sent an e-stop, as recorded with the fault."""
    return f"{getpass.getuser()}@{socket.gethostname()} pid {os.getpid()}"


def send_estop(session: zenoh.Session, run: str, reason: str = "", by: str | None = None,
               repeat: int = 3) -> str:
    """Put the e-stop of ``run`` ``repeat`` times (20 ms apart); returns the key."""
    key = keys.estop_key(run)
    body = {"op": "estop", "by": by or operator(), "reason": reason, "wall_time": time.time()}
    for i in range(max(1, repeat)):
        if i:
            time.sleep(0.02)
        # never dropped under congestion, ahead of telemetry and samples
        session.put(key, codec.encode(codec.CTL, 0, body=body),
                    congestion_control=zenoh.CongestionControl.BLOCK,
                    priority=zenoh.Priority.REAL_TIME, express=True)
    return key


def estop_text(sample: zenoh.Sample) -> str:
    """What an e-stop put says: ``e-stop on KEY [from WHO[: REASON]]`` (any payload is one)."""
    text = f"e-stop on {sample.key_expr}"
    try:
        body = codec.decode(sample.payload.to_bytes()).json() or {}
        if isinstance(body, dict) and body.get("by"):
            reason = f": {body['reason']}" if body.get("reason") else ""
            text += f" from {body['by']}{reason}"
    except Exception:  # noqa: BLE001 - any put on the key is an e-stop
        pass
    return text


class EstopListener:
    """Observer: an e-stop of the execution's run trips its supervisor (once).

    ``session``: an open Zenoh session (not closed here). ``run_id`` defaults to the
    execution's.
    """

    def __init__(self, session: zenoh.Session, run_id: str | None = None):
        self.session, self.run_id = session, run_id
        self._sub = None
        self.received: list[str] = []

    def start(self, execution) -> None:
        run = self.run_id or getattr(execution, "run_id", None) or "default"
        supervisor = execution.supervisor

        def on_estop(sample):
            text = estop_text(sample)
            self.received.append(text)
            if len(self.received) == 1:
                supervisor.trip("estop", "estop", text)
        self._sub = self.session.declare_subscriber(keys.estop_key(run), on_estop)

    bulk_signals: list[str] = []

    def observe(self, t_ns: int) -> None:
        pass

    def observe_rows(self, times_ns, values) -> None:
        pass

    def stop(self, result) -> None:
        if self._sub is not None:
            self._sub.undeclare()
            self._sub = None
