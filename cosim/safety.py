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
    name: str | None = None          # a label such as "max_line_tension", in messages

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


#: friendly names for limits in the force path: name -> (bound, unit the signal must have)
NAMED_LIMITS = {
    "max_line_tension": ("max", "N"),
    "min_pretension": ("min", "N"),
    "max_motor_speed": ("max", "rad/s"),
    "max_motor_current": ("max", "A"),
    "max_command_rate": ("max_rate", None),
}


class LimitMonitor:
    """Checks :class:`Limit` s on signals after every macro step (the master's thread).

    A broken limit is reported to the supervisor as a fault ``kind="limit"``
    from the signal's component (so the run's policy and per-component
    overrides apply), once per limit: under ``degraded`` the run goes on and
    the limit stays latched. Values and rates are in the signal's own unit;
    a rate is taken over the signal's component step (its values are held in
    between), at that component's steps only.
    """

    def __init__(self, limits: list[Limit], system, base_ns: int, step_ns: dict[str, int]):
        from .component import VarType
        from .errors import UserError
        self.items = []
        for lim in limits:
            comp, var = system.variable(lim.signal)
            if var.type != VarType.REAL:
                raise UserError(f"limit on {lim.signal}: it is {var.type.value}, "
                                "a limit needs a Real signal")
            stride = step_ns.get(comp, base_ns) // base_ns
            read = system.component(comp).reader(VarType.REAL, (var.vr,))
            self.items.append([lim, comp, read, stride, stride * base_ns / 1e9, None])
        # bounds-only limits, checked without a call when in bounds: (index, the value's
        # dict and key when the component exposes them, else None and its reader, min, max)
        self._bounded = []
        for i, (lim, comp, read, *_) in enumerate(self.items):
            if lim.max_rate is None:
                store = system.component(comp).value_store(
                    VarType.REAL, (system.variable(lim.signal)[1].vr,))
                d, key = (store[0], store[1][0]) if store else (None, None)
                self._bounded.append((i, d, key, read,
                                      -math.inf if lim.min is None else lim.min,
                                      math.inf if lim.max is None else lim.max))
        self._rated = [i for i, item in enumerate(self.items) if item[0].max_rate is not None]
        self.supervisor: Supervisor | None = None
        self.tripped: set[int] = set()

    def start(self, supervisor: Supervisor) -> None:
        """Bind the supervisor and take the initial values (the first rate's reference)."""
        self.supervisor = supervisor
        for item in self.items:
            item[5] = float(item[2]()[0])

    def check(self, n: int) -> None:
        """After macro step ``n`` - 1 ended (``n`` steps done)."""
        for i, d, key, read, lo, hi in self._bounded:
            value = d[key] if d is not None else read()[0]
            if lo <= value <= hi and value - value == 0.0:   # finite and in bounds
                continue
            self._judge(i, n, float(value))
        for i in self._rated:
            self._judge(i, n, float(self.items[i][2]()[0]))

    def _judge(self, i: int, n: int, value: float) -> None:
        item = self.items[i]
        lim, comp, read, stride, dt, prev = item
        rate_due = lim.max_rate is not None and not n % stride
        bad = lim.violation(value, prev if rate_due else None, dt)
        if rate_due or prev is None:
            item[5] = value
        if bad is not None and i not in self.tripped:
            self.tripped.add(i)
            label = f"{lim.name}: " if lim.name else ""
            self.supervisor.report(comp, "limit", label + bad)
