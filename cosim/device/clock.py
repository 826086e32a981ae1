"""The clock a device bridge and a hardware proxy read (injectable, so tests decide time).

Both sides measure only durations on their own clock (sample age, command
silence), never compare clocks across hosts. Times are integer ns.
"""

from __future__ import annotations

import time

from ..master.clock import sleep_until


class MonotonicClock:
    """``time.monotonic_ns``; ``sleep_until`` sleeps to ``spin_ns`` before and spins the rest
    (a short spin: on a shared machine spinning costs the loop its CPU share)."""

    def __init__(self, spin_ns: int = 50_000):
        self.spin_ns = spin_ns

    def now_ns(self) -> int:
        return time.monotonic_ns()

    def sleep_until(self, t_ns: int) -> None:
        sleep_until(t_ns, time.monotonic_ns, time.sleep, self.spin_ns)


class FakeClock:
    """A clock that moves only when told (``advance``); ``sleep_until`` jumps to the time."""

    def __init__(self, t_ns: int = 0):
        self.t_ns = int(t_ns)

    def now_ns(self) -> int:
        return self.t_ns

    def advance(self, seconds: float) -> None:
        self.t_ns += round(seconds * 1e9)

    def sleep_until(self, t_ns: int) -> None:
        self.t_ns = max(self.t_ns, int(t_ns))
