"""Faults and the run's supervisor: who decides that the loop goes to its safe state.

A *fault* is anything that makes the live loop unsafe to go on as it is: a
device gone silent (stale samples, lost liveliness), a NaN or out-of-range
sample, a safety limit crossed, a missed real-time deadline, an e-stop. Whoever
detects it reports it to the execution's :class:`Supervisor`:

* from the master's thread (a proxy component inside ``do_step``, a safety
  monitor, the clock): :meth:`Supervisor.report`, which acts at once;
* from any other thread (an e-stop listener, a liveliness callback):
  :meth:`Supervisor.trip`, which the execution turns into a report at the
  start of the next macro step (one attribute test per step when idle).

The action follows the source's *policy*:

``abort`` (the default)
    :class:`SafetyStop` is raised: the execution puts every component in its
    safe state, flushes the observers and ends the run with status ``lost``
    (exit 4: a device or remote went silent) or ``safe_stop`` (exit 5: any
    other fault, a limit, an e-stop).
``degraded``
    only the source component enters its safe state (once); the run goes on
    and the fault is recorded.

Every fault is kept in :attr:`Supervisor.faults`, passed to each observer
that has an ``on_fault(fault)`` method (the recorder appends it to
``faults.jsonl``), and listed in the run's result and ``summary.json``.
Times are simulation seconds.
"""

from __future__ import annotations

import math
import threading
from dataclasses import asdict, dataclass
from typing import Any

from .component import ComponentError

POLICIES = ("abort", "degraded")

#: fault kinds that mean "the device or remote is gone": status "lost", exit 4
LOST_KINDS = frozenset({"stale", "liveliness", "lost"})


@dataclass(frozen=True)
class Fault:
    """One fault. ``t``: simulation time, s; ``source``: component name (or
    ``master``, ``estop``, ``safety``); ``kind``: a short word such as
    ``stale``, ``liveliness``, ``nan``, ``range``, ``limit``, ``overrun``,
    ``estop``, ``device``; ``action``: ``stop`` or ``degraded``."""

    t: float
    source: str
    kind: str
    message: str
    action: str

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def __str__(self) -> str:
        return f"{self.source}: {self.kind}: {self.message} (t = {self.t:.6g} s)"


@dataclass(frozen=True)
class Limit:
    """A bound on one signal (``component.variable``), in the signal's own unit:
    ``min``/``max`` on the value, ``max_rate`` on its rate of change (unit/s).
    A value that is not finite always breaks it."""

    signal: str
    min: float | None = None
    max: float | None = None
    max_rate: float | None = None

    def violation(self, value: float, previous: float | None = None,
                  dt: float | None = None) -> str | None:
        """How ``value`` breaks the limit (``previous`` was ``dt`` s earlier), or None."""
        if not math.isfinite(value):
            return f"{self.signal} = {value} is not finite"
        if self.max is not None and value > self.max:
            return f"{self.signal} = {value:.6g} above its maximum {self.max:.6g}"
        if self.min is not None and value < self.min:
            return f"{self.signal} = {value:.6g} below its minimum {self.min:.6g}"
        if self.max_rate is not None and previous is not None and dt:
            rate = abs(value - previous) / dt
            if rate > self.max_rate:
                return (f"{self.signal} changes at {rate:.6g}/s, above its rate limit "
                        f"{self.max_rate:.6g}/s")
        return None


class SafetyStop(ComponentError):
    """Raised to stop a run on a fault; the execution enters the safe state."""

    def __init__(self, fault: Fault):
        super().__init__(f"{fault.kind}: {fault.message}", fault.source, fault.t)
        self.fault = fault
        self.lost = fault.kind in LOST_KINDS
        self.status = "lost" if self.lost else "safe_stop"
        self.exit_code = 4 if self.lost else 5


class Supervisor:
    """Records faults and applies the run's policy (see the module docstring).

    ``policy``: the default for every source; ``policies``: per source
    (component name) overrides.
    """

    def __init__(self, policy: str = "abort", policies: dict[str, str] | None = None):
        for p in [policy, *(policies or {}).values()]:
            if p not in POLICIES:
                raise ValueError(f"unknown fault policy '{p}', expected one of {POLICIES}")
        self.policy = policy
        self.policies = dict(policies or {})
        self.faults: list[Fault] = []
        self.pending = False             # set by trip() from another thread
        self._queue: list[tuple[str, str, str]] = []
        self._lock = threading.Lock()
        self._execution = None
        self._degraded: set[str] = set()

    def attach(self, execution) -> None:
        """Bind to an execution (its clock time and components)."""
        self._execution = execution

    def policy_for(self, source: str) -> str:
        return self.policies.get(source, self.policy)

    def _now(self) -> float:
        ex = self._execution
        return ex.time_ns / 1e9 if ex is not None else 0.0

    def report(self, source: str, kind: str, message: str, t: float | None = None) -> Fault:
        """A fault seen on the master's thread: record it and act (may raise SafetyStop)."""
        policy = self.policy_for(source)
        action = "degraded" if policy == "degraded" else "stop"
        fault = Fault(self._now() if t is None else float(t), source, kind, message, action)
        self._record(fault)
        if action == "stop":
            raise SafetyStop(fault)
        if source not in self._degraded:
            self._degraded.add(source)
            comp = self._component(source)
            if comp is not None:
                comp.enter_safe_state()
        return fault

    def trip(self, source: str, kind: str, message: str) -> None:
        """A fault seen on another thread (thread-safe); acted on at the next macro step."""
        with self._lock:
            self._queue.append((source, kind, message))
            self.pending = True

    def check(self) -> None:
        """Turn pending trips into reports; called by the execution between steps."""
        with self._lock:
            queued, self._queue, self.pending = self._queue, [], False
        for source, kind, message in queued:
            self.report(source, kind, message)

    def _component(self, name: str):
        ex = self._execution
        if ex is None or name not in ex.system.entries:
            return None
        return ex.system.entries[name].component

    def _record(self, fault: Fault) -> None:
        self.faults.append(fault)
        ex = self._execution
        for obs in (ex.observers if ex is not None else ()):
            hook = getattr(obs, "on_fault", None)
            if hook is not None:
                hook(fault)
