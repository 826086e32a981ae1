"""``HardwareProxy``: a device on its own clock, seen by the master as a component.

The device cannot be paused or asked to step. Every macro step ``do_step(t, dt)``
sends the inputs as one COMMAND (seq, the master's ``t`` and ``dt``) and makes
the latest SAMPLE the outputs: held (``sample="hold"``) or extrapolated
linearly to now from the last two samples (``"linear"``, at most
``stale_after`` ahead). Recorded per step as ordinary outputs:

``sample_age``  s, local time since the latest sample arrived
``sample_gaps``  samples lost so far (sequence jumps)
``sample_duplicates``  samples that came twice or out of order
``late_commands``  steps in which the device's ack did not advance although the previous
    command was not acknowledged yet (a command stuck on the way; a device whose acks lag
    by a steady latency counts only its first steps, until the first ack)
``device_flags``  the device's state bits (docs/device_protocol.md)
``command_gap``  s, local time between this step's command and the previous one (the
    master's timing as the device sees it: ``dt`` when the loop holds real time)
``loop_delay``  s, command-to-sample loop delay: local time from sending the command
    the latest sample acknowledges to the arrival of the first sample acknowledging it
    (transport both ways, the device's pick-up, and its latency when its driver acks
    commands in effect, as the ``emulated`` one does); 0 until the first ack

Faults, reported to the run's :class:`~cosim.safety.Supervisor` in the step
that sees them (once until the condition clears): ``liveliness`` (the bridge's
token went), ``stale`` (``sample_age > stale_after``), ``nan``, ``range`` (an
output outside the device's declared min/max), ``estop`` and ``device`` (the
device reports it went safe by itself: watchdog or a refused command). In the
safe state (a stopped run, or this proxy degraded) the commands carry the
safe values and the SAFE flag. Time comes from ``clock`` (injectable).
"""

from __future__ import annotations

import math
import time
from collections import deque
from typing import Mapping

from ..component import Component, ComponentError, ModelDescription, Real, Variable
from ..errors import UserError
from ..safety import POLICIES, Fault, SafetyStop, Supervisor
from .clock import MonotonicClock
from .protocol import ESTOP, LIMIT, SAFE, WATCHDOG, DeviceInfo, encode_command, flag_text

DIAGNOSTICS = ("sample_age", "sample_gaps", "sample_duplicates", "late_commands", "device_flags",
               "command_gap", "loop_delay")
SECONDS = ("sample_age", "command_gap", "loop_delay")
SAMPLING = ("hold", "linear")


def proxy_description(info: DeviceInfo) -> ModelDescription:
    """The proxy's variables: the device's inputs and outputs, then the diagnostics."""
    taken = [s.name for s in info.inputs + info.outputs]
    clash = sorted(set(taken) & set(DIAGNOSTICS))
    dup = sorted({n for n in taken if taken.count(n) > 1})
    bad = [n for n in taken if not n.isidentifier()]
    if clash or dup or bad:
        raise UserError(f"device '{info.name}' declares unusable variable names: "
                        + "; ".join(x for x in (
                            f"reserved by the proxy: {', '.join(clash)}" if clash else "",
                            f"twice: {', '.join(dup)}" if dup else "",
                            f"not identifiers: {', '.join(bad)}" if bad else "") if x))
    safe = info.safe_values()
    variables: list[Variable] = [s.variable("input", safe[i]) for i, s in enumerate(info.inputs)]
    variables += [s.variable("output") for s in info.outputs]
    variables += [Real(n, "output", 0.0, "s" if n in SECONDS else "1", d)
                  for n, d in zip(DIAGNOSTICS, (
                      "time since the latest sample arrived", "samples lost (sequence jumps)",
                      "samples received twice or out of order",
                      "steps in which the ack stalled behind an unacknowledged command",
                      "device state bits (1 safe, 2 watchdog, 4 e-stop, 8 limit)",
                      "time between this command and the previous one",
                      "command sent to its first acknowledging sample"))]
    variables = [Variable(**{**v.__dict__, "vr": i}) for i, v in enumerate(variables)]
    return ModelDescription(type_name=f"device:{info.name}", variables=variables,
                            description=f"hardware proxy of device '{info.name}'")


class HardwareProxy(Component):
    """Component ``name`` standing for the device behind ``link`` (see the module docstring).

    ``link``: a :class:`cosim.device.link.ZenohLink` (or any object with ``info``,
    ``samples``, ``alive``, ``lost_reason``, ``send(bytes)``, ``close()``,
    ``on_estop``). ``safe``: input values of the safe command (default: the
    device's own). ``on_fault``: this proxy's fault policy (abort/degraded;
    None: the run's).
    """

    def __init__(self, name: str, link, stale_after: float = 0.05, sample: str = "hold",
                 safe: Mapping[str, float] | None = None, on_fault: str | None = None,
                 clock=None, first_sample_timeout: float = 5.0):
        if sample not in SAMPLING:
            raise UserError(f"sample: {sample!r}, expected one of {', '.join(SAMPLING)}")
        if on_fault is not None and on_fault not in POLICIES:
            raise UserError(f"on_fault: {on_fault!r}, expected one of {', '.join(POLICIES)}")
        if not (isinstance(stale_after, (int, float)) and 0 < stale_after < math.inf):
            raise UserError(f"stale_after must be a time in seconds > 0, got {stale_after!r}")
        self.name, self.link, self.info = name, link, link.info
        self.description = proxy_description(self.info)
        self.stale_ns = round(stale_after * 1e9)
        self.stale_after = stale_after
        self.linear = sample == "linear"
        self.on_fault = on_fault
        self.clock = clock or MonotonicClock()
        self.first_sample_timeout = first_sample_timeout
        names = [s.name for s in self.info.inputs]
        safe_map = {**self.info.safe, **dict(safe or {})}
        unknown = sorted(set(safe or {}) - set(names))
        if unknown:
            raise UserError(f"safe: {', '.join(unknown)} not an input of device "
                            f"'{self.info.name}' (inputs: {', '.join(names) or 'none'})")
        self.safe_values = [float(safe_map.get(n, 0.0)) for n in names]
        self.n_in, self.n_out = len(self.info.inputs), len(self.info.outputs)
        self._inputs = list(self.safe_values)
        self._outputs = [0.0] * (self.n_out + len(DIAGNOSTICS))
        self._ranges = [(s.name, s.min, s.max) for s in self.info.outputs]
        self._seq = 0
        self._t = self._dt = 0.0            # s, of the last command sent
        self._sent_ns: int | None = None
        self._gap = 0.0
        self._late = 0
        self._counted = 0                   # the last command counted as late
        self._ack_before = 0                # the ack at the previous update
        self._sent = deque(maxlen=100_000)  # (seq, local send ns) not acknowledged yet
        self._loop_delay = 0.0
        self._safe = False
        self._active: set[str] = set()      # fault kinds reported and not cleared yet
        self._supervisor: Supervisor | None = None
        self._estop: str | None = None
        self.t_safe_ns: int | None = None   # clock time the safe command first went out
        link.on_estop = self._on_estop

    # supervision ---------------------------------------------------------
    def attach_supervisor(self, supervisor: Supervisor, name: str) -> None:
        self._supervisor = supervisor
        if self.on_fault is not None:
            supervisor.policies.setdefault(name, self.on_fault)
        if self._estop is not None:
            supervisor.trip(self.name, "estop", self._estop)

    def _on_estop(self, message: str) -> None:
        """The master's e-stop listener (a Zenoh thread): trip the supervisor."""
        self._estop = message
        if self._supervisor is not None:
            self._supervisor.trip(self.name, "estop", message)

    def _fault(self, kind: str, message: str, t: float) -> None:
        if kind in self._active:
            return
        self._active.add(kind)
        if self._supervisor is None:
            raise SafetyStop(Fault(t, self.name, kind, message, "stop"))
        self._supervisor.report(self.name, kind, message)
        if not self._safe:          # degraded (the supervisor may have done it already)
            self.enter_safe_state()

    # lifecycle -----------------------------------------------------------
    def enter_initialization_mode(self):
        deadline = time.monotonic() + self.first_sample_timeout
        while self.link.samples.snapshot().last is None:
            if not self.link.alive:
                raise ComponentError(f"device '{self.info.name}': {self.link.lost_reason}",
                                     self.name)
            if time.monotonic() > deadline:
                raise ComponentError(f"no sample from device '{self.info.name}' within "
                                     f"{self.first_sample_timeout:g} s", self.name)
            time.sleep(0.005)
        self._update()

    def do_step(self, t, dt):
        self._send(t, dt)
        snap = self._update()
        if not self.link.alive:
            self._fault("liveliness", f"device '{self.info.name}': {self.link.lost_reason}", t)
        last = snap.last
        age = self._outputs[self.n_out]
        if age * 1e9 > self.stale_ns:
            self._fault("stale", f"latest sample of device '{self.info.name}' is "
                        f"{age * 1e3:.1f} ms old (stale_after {self.stale_after * 1e3:g} ms)", t)
        else:
            self._active.discard("stale")
        if last is None:
            return
        values = last.values
        if not all(math.isfinite(x) for x in values):
            bad = [s.name for s, x in zip(self.info.outputs, values) if not math.isfinite(x)]
            self._fault("nan", f"device '{self.info.name}' sent non-finite {', '.join(bad)}", t)
        else:
            self._active.discard("nan")
        out = [f"{n} = {x:.6g} outside [{lo}, {hi}]" for (n, lo, hi), x in zip(self._ranges, values)
               if (lo is not None and x < lo) or (hi is not None and x > hi)]
        if out:
            self._fault("range", f"device '{self.info.name}': {'; '.join(out)}", t)
        else:
            self._active.discard("range")
        if last.flags & ESTOP:
            self._fault("estop", f"device '{self.info.name}' reports an e-stop", t)
        if last.flags & (WATCHDOG | LIMIT) and not self._safe:
            self._fault("device", f"device '{self.info.name}' went safe by itself "
                        f"({flag_text(last.flags)})", t)

    def _send(self, t: float, dt: float) -> None:
        self._seq += 1
        now = self.clock.now_ns()
        self._gap = (now - self._sent_ns) / 1e9 if self._sent_ns is not None else 0.0
        self._sent_ns = now
        self._sent.append((self._seq, now))
        flags = SAFE if self._safe else 0
        values = self.safe_values if self._safe else self._inputs
        self.link.send(encode_command(self._seq, values, round(t * 1e9), round(dt * 1e9),
                                      self.info.input_schema, flags))
        self._t, self._dt = t, dt

    def _update(self):
        snap = self.link.samples.snapshot()
        now = self.clock.now_ns()          # after the snapshot: ages are never negative
        last, prev = snap.last, snap.previous
        out = self._outputs
        if last is None:
            age = math.inf
        else:
            age = (now - last.recv_ns) / 1e9
            if self.linear and prev is not None and last.t_ns > prev.t_ns:
                h = min(max(age, 0.0), self.stale_after) * 1e9 / (last.t_ns - prev.t_ns)
                out[:self.n_out] = [b + (b - a) * h for a, b in zip(prev.values, last.values)]
            else:
                out[:self.n_out] = last.values
            if (self._seq > 1 and last.ack < self._seq - 1 and last.ack <= self._ack_before
                    and self._counted < self._seq - 1):
                self._late += 1            # the previous command, not acknowledged yet
                self._counted = self._seq - 1
            if last.ack > self._ack_before:
                self._ack_before = last.ack
                self._measure_loop(last.ack, snap.ack_recv_ns)
        n = self.n_out
        out[n:] = [age, snap.gaps, snap.duplicates, self._late,
                   last.flags if last is not None else 0, self._gap, self._loop_delay]
        return snap

    def _measure_loop(self, ack: int, ack_recv_ns: int | None) -> None:
        sent = self._sent
        while sent and sent[0][0] < ack:
            sent.popleft()
        if sent and sent[0][0] == ack and ack_recv_ns is not None:
            self._loop_delay = (ack_recv_ns - sent[0][1]) / 1e9

    def enter_safe_state(self):
        self._safe = True
        if self.t_safe_ns is None:
            self.t_safe_ns = self.clock.now_ns()
        if self.link.alive:
            self._send(self._t, self._dt)

    def terminate(self):
        if not self._safe:
            self._safe = True
            if self.link.alive:
                self._send(self._t, self._dt)

    def free(self):
        self.link.close()

    # values --------------------------------------------------------------
    def get_real(self, vrs):
        n = self.n_in
        return [self._outputs[vr - n] if vr >= n else self._inputs[vr] for vr in vrs]

    def set_real(self, vrs, values):
        for vr, x in zip(vrs, values):
            if vr >= self.n_in:
                raise ComponentError(f"{self.description.by_vr[vr].name} is an output", self.name)
            self._inputs[vr] = float(x)

    get_integer = get_boolean = get_real
    set_integer = set_boolean = set_real

    def reader(self, vtype, vrs):
        n, out = self.n_in, self._outputs
        if all(vr >= n for vr in vrs):
            pos = [vr - n for vr in vrs]
            return lambda: [out[p] for p in pos]
        return super().reader(vtype, vrs)

    def writer(self, vtype, vrs):
        inputs = self._inputs
        if all(vr < self.n_in for vr in vrs):
            def write(values):
                for vr, x in zip(vrs, values):
                    inputs[vr] = float(x)
            return write
        return super().writer(vtype, vrs)
