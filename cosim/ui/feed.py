"""A run's telemetry as rows, for the page: subscribe over Zenoh, merge, buffer.

The run's :class:`~cosim.bus.telemetry.TelemetryPublisher` puts one message per
component per observation, all with the same ``seq``; :class:`TelemetryFeed`
merges them back into rows like the recording's (``time`` in s, one column per
``component.variable``, plus ``wall``: the arrival time, s since the epoch). A row
is complete when every component seen so far gave its part (from the second row on:
the first row teaches which components there are), or when a newer row begins (the
missing values are NaN). The newest ``capacity`` rows are kept; every
reader keeps its own cursor (:meth:`since`). The run's events (faults, its end)
come from ``cosim/v1/<run>/events``. Thread-safe: Zenoh callbacks write, the
page's callbacks read.
"""

from __future__ import annotations

import itertools
import math
import sys
import threading
import time
from collections import deque
from typing import Callable, Sequence

from ..bus import codec, keys

NAN = float("nan")


class TelemetryFeed:
    """Rows and events of run ``run`` from ``session`` (call :meth:`start`, then :meth:`stop`)."""

    def __init__(self, session, run: str, capacity: int = 20000,
                 wall: Callable[[], float] = time.time):
        self.session, self.run = session, keys.check_chunk(run, "run id")
        self.capacity = int(capacity)
        self.wall = wall
        self.columns: list[str] = []          # "comp.var", in the order first seen
        self._idx: dict[str, int] = {}
        self.components: list[str] = []
        self.faults: list[dict] = []
        self.end: dict | None = None          # the run's end event, once it came
        self.last_seen: dict[str, float] = {} # component -> wall time of its last message
        self._rows: deque = deque(maxlen=self.capacity)
        self._count = 0                       # rows ever completed
        self._pending: dict[int, tuple[dict, set]] = {}
        self._done = 0                        # highest seq completed
        self._lock = threading.Lock()
        self._subs: list = []
        self.listeners: list[Callable[[], None]] = []   # called (Zenoh thread) on new rows

    # bus side --------------------------------------------------------------------
    def start(self) -> "TelemetryFeed":
        self._subs = [
            self.session.declare_subscriber(keys.telemetry_key(self.run, "*"), self._telemetry),
            self.session.declare_subscriber(keys.events_key(self.run), self._event)]
        return self

    def stop(self) -> None:
        for s in self._subs:
            s.undeclare()
        self._subs = []

    def _telemetry(self, sample) -> None:
        try:
            msg = codec.decode(sample.payload.to_bytes())
            _, comp = keys.parse_telemetry_key(sample.key_expr)
            names = (msg.json() or {}).get("names") if msg.kind == codec.TELEMETRY else None
            if not isinstance(names, list) or len(names) != len(msg.values):
                raise ValueError("not a TELEMETRY message with its variable names")
        except (codec.CodecError, ValueError, AttributeError) as e:
            print(f"warning: cosim ui: {sample.key_expr}: {e}", file=sys.stderr)
            return
        self.add(comp, msg.seq, msg.t_ns, names, msg.values)

    def _event(self, sample) -> None:
        try:
            body = codec.decode(sample.payload.to_bytes()).json()
        except codec.CodecError as e:
            print(f"warning: cosim ui: {sample.key_expr}: {e}", file=sys.stderr)
            return
        if isinstance(body, dict):
            self.add_event(body)

    # merging ---------------------------------------------------------------------
    def add(self, comp: str, seq: int, t_ns: int, names: Sequence[str],
            values: Sequence[float]) -> None:
        """One component's part of row ``seq`` (what a TELEMETRY message carries)."""
        now = self.wall()
        with self._lock:
            self.last_seen[comp] = now
            if comp not in self.components:
                self.components.append(comp)
            for n in names:
                col = f"{comp}.{n}"
                if col not in self._idx:
                    self._idx[col] = len(self.columns)
                    self.columns.append(col)
            if seq <= self._done:
                return                        # late part of a row already shown
            row, parts = self._pending.setdefault(seq, ({"time": t_ns / 1e9}, set()))
            row["wall"] = now
            for n, v in zip(names, values):
                row[f"{comp}.{n}"] = v
            parts.add(comp)
            before = self._count
            for s in sorted(self._pending):
                if s < seq or (self._count and len(self._pending[s][1]) >= len(self.components)):
                    self._complete(s)
                else:
                    break
            fresh = self._count > before
        if fresh:
            for call in list(self.listeners):
                call()

    def _complete(self, seq: int) -> None:
        row, _ = self._pending.pop(seq)
        self._done = seq
        self._rows.append(row)
        self._count += 1

    def add_event(self, body: dict) -> None:
        with self._lock:
            if body.get("event") == "fault":
                self.faults.append(body)
            elif body.get("event") == "end":
                self.end = body

    # reading ---------------------------------------------------------------------
    def since(self, cursor: int, columns: Sequence[str]) -> tuple[int, dict[str, list]]:
        """Rows completed after ``cursor`` (0: from the oldest kept) as column lists
        (``time``, ``wall`` and ``columns``; NaN where a row has no value); the new cursor."""
        with self._lock:
            first = self._count - len(self._rows)
            start = max(cursor, first)
            count = self._count
            new = itertools.islice(reversed(self._rows), count - start)
            rows = list(new)[::-1] if start < count else []
        data = {c: [r.get(c, NAN) for r in rows] for c in ("time", "wall", *columns)}
        return count, data

    def latest(self, column: str) -> float:
        """The newest value of ``column`` (NaN if none)."""
        with self._lock:
            for r in reversed(self._rows):
                v = r.get(column)
                if v is not None:
                    return v
        return NAN

    def state(self, window_s: float = 5.0) -> dict:
        """The run's state as the telemetry shows it: ``time`` (s), ``rtf`` (simulated s
        per wall s over the last ``window_s`` of arrivals), ``lateness_p99`` (s, over the
        ``master.lateness`` samples received in that window), ``missed`` (``master.overruns``),
        ``silent`` (s since the last message), ``faults``, ``end``, ``devices``."""
        now = self.wall()
        with self._lock:
            rows = list(self._rows)
            faults, end = list(self.faults), self.end
            last = dict(self.last_seen)
            cols = list(self.columns)
        recent = [r for r in rows if r["wall"] >= now - window_s]
        st = {"time": rows[-1]["time"] if rows else None, "rtf": None, "lateness_p99": None,
              "missed": None, "silent": now - max(last.values()) if last else None,
              "faults": faults, "end": end, "rows": len(rows), "devices": {}}
        if len(recent) >= 2 and recent[-1]["wall"] > recent[0]["wall"]:
            st["rtf"] = ((recent[-1]["time"] - recent[0]["time"])
                         / (recent[-1]["wall"] - recent[0]["wall"]))
        late = sorted(v for r in recent if not math.isnan(v := r.get("master.lateness", NAN)))
        if late:
            st["lateness_p99"] = late[min(len(late) - 1, math.ceil(0.99 * len(late)) - 1)]
        if rows and "master.overruns" in rows[-1]:
            st["missed"] = rows[-1]["master.overruns"]
        for c in cols:
            comp, _, var = c.partition(".")
            if var == "sample_age" and rows:
                st["devices"][comp] = {
                    "sample_age": rows[-1].get(c, NAN),
                    "device_flags": rows[-1].get(f"{comp}.device_flags", NAN),
                    "silent": now - last.get(comp, now)}
        return st
