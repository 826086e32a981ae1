"""Clocks that pace an execution.

The master asks the clock to wait until simulation time ``t_ns`` may begin
(:meth:`wait_until`), then tells it when the macro step's computation is done
(:meth:`step_done`). :class:`SimulationClock` never waits (offline runs, as
fast as possible); :class:`WallClock` keeps simulation time on the wall clock
(real-time runs with hardware in the loop).

Real-time terms (all wall-clock seconds; with ``speed`` s the wall period of a
macro step of h s is P = h / s):

* the *deadline* of macro step n is ``w0 + n P``: when it is due to start;
* its *lateness* is how long after its deadline it actually started (>= 0);
* its *compute time* is the wall time from that start to the end of the step
  (events and every component's ``do_step``);
* a *missed deadline* (an *overrun*) is a step that starts more than
  ``tolerance`` late (default 10 % of P): the steps before it took too long, or
  the OS woke the master too late. The ``overrun`` policy then acts:

  ``catch-up`` (default)
      the late step and the ones after it run back to back, without waiting,
      until a step is on time again; simulation time stays tied to the wall
      clock (it lags only while catching up).
  ``skip``
      the missed deadlines are dropped: the schedule moves on by the k whole
      periods (k = ceil(lateness / P)) that were missed, and the step waits
      for the first deadline still ahead. Every simulated step keeps its h, so
      from then on simulation time lags the wall clock by k P more
      (``master.lag``); the phase of the grid is kept.
  ``abort``
      the run stops in its safe state: a fault ``kind="overrun"`` from source
      ``master`` through the run's :class:`~cosim.safety.Supervisor`.

The watchdog (``max_lateness_s``) reports a fault ``overrun`` whenever a step
starts later than that, whatever the policy.

:class:`WallClock` exposes its measurements as the outputs of a component
(:class:`ClockSignals`) that the execution adds to the system as ``master``,
so they are recorded, plotted, limited and checked like any signal: the row at
time t_(n+1) holds step n's ``master.lateness`` and ``master.compute`` (s),
``master.overruns`` (missed deadlines so far) and ``master.lag`` (s). The time
source (``now_ns``) and ``sleep`` are injectable, so the policies are tested
with a fake clock.
"""

from __future__ import annotations

import logging
import time
from array import array
from typing import Callable

from ..component import ComponentError, NativeComponent, Real

log = logging.getLogger("cosim.master")

OVERRUN_POLICIES = ("catch-up", "skip", "abort")


def sleep_until(deadline_ns: int, now_ns: Callable[[], int], sleep: Callable[[float], None],
                spin_ns: int) -> int:
    """Wait for ``deadline_ns`` on the clock ``now_ns``: ``sleep`` (s) until ``spin_ns``
    before it, then spin the rest (a sleep alone wakes up too late). Returns the time
    then, ns. The one wait of the wall clock, the device bridge and the bare benchmark loop.
    """
    now = now_ns()
    if now < deadline_ns:
        if deadline_ns - now > spin_ns:
            sleep((deadline_ns - now - spin_ns) / 1e9)
        now = now_ns()
        while now < deadline_ns:
            now = now_ns()
    return now


class SimulationClock:
    """As fast as possible."""

    real_time = False
    overruns = 0
    max_lateness_s = 0.0
    signals = None

    def start(self, t0_ns: int, base_ns: int = 0, supervisor=None) -> None:
        pass

    def wait_until(self, t_ns: int) -> None:
        pass

    def step_done(self) -> None:
        pass

    def stop(self) -> None:
        pass

    def report(self) -> dict | None:
        return None


class ClockSignals(NativeComponent):
    """The real-time clock's measurements as signals (written by the clock, not stepped)."""

    type_name = "master_clock"
    variables = [
        Real("lateness", "output", 0.0, "s", "how late the last macro step started"),
        Real("compute", "output", 0.0, "s", "wall time the last macro step took"),
        Real("overruns", "output", 0.0, "1", "missed deadlines so far"),
        Real("lag", "output", 0.0, "s", "simulation time behind the wall clock (skip)"),
    ]

    def step(self, t, dt):
        pass


def percentiles(values, qs=(50, 99)) -> dict:
    """``{"p50": .., "p99": .., "max": ..}`` of ``values`` (s), None when empty."""
    import numpy as np
    if not len(values):
        return {f"p{q}": None for q in qs} | {"max": None}
    a = np.frombuffer(values, dtype=float) if isinstance(values, array) else np.asarray(values)
    out = {f"p{q}": float(np.percentile(a, q)) for q in qs}
    out["max"] = float(a.max())
    return out


class WallClock:
    """Paces simulation time to wall time, scaled by ``speed`` (1.0 = real time).

    ``tolerance_s``: lateness above which a step is a missed deadline (default
    10 % of the wall period); ``overrun``: the policy then (module docstring);
    ``max_lateness_s``: the watchdog. Waiting sleeps until ``spin_s`` before
    the deadline and spins the rest, which keeps jitter well below a 1 ms step
    on an idle Linux machine. ``hardening`` (:class:`cosim.master.hardening.
    Hardening`) is applied when the loop starts and undone when it ends.
    ``now_ns`` (an integer ns monotonic clock) and ``sleep`` (s) are the time
    source, injectable for tests.
    """

    real_time = True

    def __init__(self, speed: float = 1.0, tolerance_s: float | None = None,
                 max_lateness_s: float | None = None, overrun: str = "catch-up",
                 hardening=None, spin_s: float = 5e-4,
                 now_ns: Callable[[], int] = time.perf_counter_ns,
                 sleep: Callable[[float], None] = time.sleep):
        if not speed > 0:
            raise ValueError("speed must be > 0")
        if overrun not in OVERRUN_POLICIES:
            raise ValueError(f"unknown overrun policy '{overrun}', expected one of "
                             f"{', '.join(OVERRUN_POLICIES)}")
        self.speed = speed
        self.tolerance_s = tolerance_s
        self.max_lateness_ns = None if max_lateness_s is None else int(max_lateness_s * 1e9)
        self.policy = overrun
        self.hardening = hardening
        self.spin_ns = int(spin_s * 1e9)
        self._now, self._sleep = now_ns, sleep
        self.signals = ClockSignals("master")
        self.supervisor = None
        self.overruns = 0              # missed deadlines
        self.skipped = 0               # deadlines dropped by "skip"
        self.lag_ns = 0
        self.lateness = array("d")     # s, one per macro step
        self.compute = array("d")
        self._period = self.tolerance_ns = None
        self._start_ns = None

    @property
    def max_lateness_s(self) -> float:
        return max(self.lateness, default=0.0)

    def start(self, t0_ns: int, base_ns: int = 1_000_000, supervisor=None) -> None:
        """Begin (or resume) pacing: simulation time ``t0_ns`` is now."""
        self._period = int(base_ns / self.speed)
        tol = 0.1 * self._period / 1e9 if self.tolerance_s is None else self.tolerance_s
        self.tolerance_ns = int(tol * 1e9)
        self.supervisor = supervisor
        if self.hardening is not None:
            self.hardening.apply()
        self._t0 = t0_ns
        self._w0 = self._now()

    def stop(self) -> None:
        """The loop ended: undo the hardening."""
        if self.hardening is not None:
            self.hardening.restore()

    def _fault(self, message: str, t_ns: int) -> None:
        if self.supervisor is None:
            raise ComponentError(message, "master", t_ns / 1e9)
        self.supervisor.report("master", "overrun", message, t_ns / 1e9)

    def wait_until(self, t_ns: int) -> None:
        deadline = self._w0 + int((t_ns - self._t0) / self.speed)
        now = self._wait(deadline)
        late = now - deadline
        if late > self.tolerance_ns or (self.max_lateness_ns is not None
                                        and late > self.max_lateness_ns):
            now = self._wait(self._overrun(late, deadline, t_ns))
        self._start_ns = now
        self._late = late

    def _wait(self, deadline: int) -> int:
        """Sleep until ``spin`` before ``deadline``, spin the rest; the time then (ns)."""
        return sleep_until(deadline, self._now, self._sleep, self.spin_ns)

    def _overrun(self, late: int, deadline: int, t_ns: int) -> int:
        """Watchdog and overrun policy for a step ``late`` ns late; its new deadline."""
        ms = late / 1e6
        if self.max_lateness_ns is not None and late > self.max_lateness_ns:
            self._fault(f"real-time watchdog: step started {ms:.3f} ms late "
                        f"(limit {self.max_lateness_ns / 1e6:.3f} ms)", t_ns)
        if late <= self.tolerance_ns:
            return deadline
        self.overruns += 1
        if self.policy == "abort":
            self._fault(f"missed deadline: step started {ms:.3f} ms late "
                        f"(tolerance {self.tolerance_ns / 1e6:.3f} ms, overrun policy abort)",
                        t_ns)
        elif self.policy == "skip":
            k = -(-late // self._period)
            self.skipped += k
            self.lag_ns += k * self._period
            self._w0 += k * self._period
            log.info("t = %.6g s: step %.3f ms late, skipped %d deadline(s); simulation "
                     "now %.6g s behind the wall clock", t_ns / 1e9, ms, k, self.lag_ns / 1e9)
            return deadline + k * self._period
        return deadline

    def step_done(self) -> None:
        """The macro step's computation ended: record its lateness and compute time."""
        late, compute = self._late / 1e9, (self._now() - self._start_ns) / 1e9
        self.lateness.append(late)
        self.compute.append(compute)
        s = self.signals
        s.lateness, s.compute, s.overruns, s.lag = late, compute, float(self.overruns), \
            self.lag_ns / 1e9

    def report(self) -> dict:
        """Statistics of the run so far (s), for the summary."""
        n = len(self.lateness)
        return {"speed": self.speed, "overrun_policy": self.policy,
                "period_s": (self._period or 0) / 1e9,
                "tolerance_s": (self.tolerance_ns or 0) / 1e9,
                "watchdog_s": None if self.max_lateness_ns is None else self.max_lateness_ns / 1e9,
                "steps": n, "lateness_s": percentiles(self.lateness),
                "compute_s": percentiles(self.compute),
                "missed_deadlines": self.overruns,
                "missed_fraction": self.overruns / n if n else 0.0,
                "skipped_deadlines": self.skipped, "lag_s": self.lag_ns / 1e9,
                "hardening": self.hardening.report() if self.hardening is not None else []}
