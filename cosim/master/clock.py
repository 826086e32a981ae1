"""Clocks that pace an execution.

The master asks the clock to wait until simulation time ``t_ns`` may begin.
:class:`SimulationClock` never waits (offline runs, as fast as possible);
:class:`WallClock` keeps simulation time on the wall clock (real-time runs with
hardware in the loop) and counts overruns: macro steps that started late.
"""

from __future__ import annotations

import time

from ..component import ComponentError


class SimulationClock:
    """As fast as possible."""

    real_time = False
    overruns = 0
    max_lateness_s = 0.0

    def start(self, t0_ns: int) -> None:
        pass

    def wait_until(self, t_ns: int) -> None:
        pass


class WallClock:
    """Paces simulation time to wall time, scaled by ``speed`` (1.0 = real time).

    ``tolerance_s``: lateness above which a step counts as an overrun.
    ``max_lateness_s``: the watchdog; a macro step starting later than this
    stops the run (a :class:`ComponentError`, so components go to their safe
    state). Waiting sleeps until ~0.5 ms before the deadline and spins the rest,
    which keeps jitter well below a 1 ms step on an idle Linux machine.
    """

    real_time = True

    def __init__(self, speed: float = 1.0, tolerance_s: float = 1e-3,
                 max_lateness_s: float | None = None):
        if not speed > 0:
            raise ValueError("speed must be > 0")
        self.speed = speed
        self.tolerance_ns = int(tolerance_s * 1e9)
        self.max_lateness_ns = None if max_lateness_s is None else int(max_lateness_s * 1e9)
        self.overruns = 0
        self.max_lateness_s = 0.0

    def start(self, t0_ns: int) -> None:
        self._t0 = t0_ns
        self._w0 = time.perf_counter_ns()

    def wait_until(self, t_ns: int) -> None:
        deadline = self._w0 + int((t_ns - self._t0) / self.speed)
        now = time.perf_counter_ns()
        late = now - deadline
        if late > 0:
            if late > self.tolerance_ns:
                self.overruns += 1
            self.max_lateness_s = max(self.max_lateness_s, late / 1e9)
            if self.max_lateness_ns is not None and late > self.max_lateness_ns:
                raise ComponentError(f"real-time watchdog: step started {late / 1e6:.2f} ms "
                                     f"late (limit {self.max_lateness_ns / 1e6:.2f} ms)",
                                     "master", t_ns / 1e9)
            return
        if deadline - now > 500_000:
            time.sleep((deadline - now - 500_000) / 1e9)
        while time.perf_counter_ns() < deadline:
            pass
