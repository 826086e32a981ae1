"""The ``emulated`` driver: registered component types or FMUs run on the wall clock
as a stand-in device (what CI and people without a rig use).

Options::

    step: 0.001                  # s, the internal system's step
    components: {winch: {type: motor_winch, parameters: {...}}, ...}   # as in a scenario
    connections: [winch.l_w -> vessel.l_w, ...]
    inputs: {u: winch.u, z_osc: vessel.z_osc}       # device input -> internal input
    outputs: {f_meas: ring.f_meas, T: vessel.T}      # device output -> internal output
    latency: 0.0                 # s, a command takes effect this long after it arrived
    jitter: 0.0                  # s, plus a uniform random 0..jitter
    drop: 0.0                    # probability that a sample is not sent
    noise: {f_meas: 0.02}        # white-noise std added to an output, its unit
    seed: 0

The internal system steps Gauss-Seidel from bridge time 0 (``open``) to the
bridge's clock at every read; commands wait in a queue until their time.

When a command takes effect: a command that arrived at t is *due* at t + latency
(+ jitter); it is the input of the internal step that ends at the first step
boundary at or after its due time, so its effect is in the outputs from that
boundary on.  This is the master's Gauss-Seidel convention (an input sampled at a
communication point acts over the step that ends there): a unit gain inside
shows a command exactly ``latency`` after it arrived (on the step grid), and a
dynamic system inside matches the same system simulated in-process behind a
``pure_delay`` of ``latency``.  (Setting it at the boundary instead and letting
the next step show it would add one internal step to every feed-through path.)
A safe command is a command due now.  The bridge acknowledges a command when it
is in effect (:meth:`EmulatedDriver.in_effect`), so the proxy's ``loop_delay``
includes the latency.
"""

from __future__ import annotations

import bisect
import math
import random
from typing import Union

from pydantic import Field

from ..errors import UserError
from ..master import Execution, System
from ..scenario.builder import connection_ends, make_component
from ..scenario.schema import ComponentSpec, ConnectionSpec
from .config import _Spec, validate_options
from .driver import Driver
from .protocol import Signal


class EmulatedOptions(_Spec):
    step: float = Field(0.001, gt=0, le=1, allow_inf_nan=False)
    components: dict[str, ComponentSpec]
    connections: list[Union[str, ConnectionSpec]] = Field(default_factory=list)
    inputs: dict[str, str]
    outputs: dict[str, str]
    latency: float = Field(0.0, ge=0, le=10, allow_inf_nan=False)
    jitter: float = Field(0.0, ge=0, le=10, allow_inf_nan=False)
    drop: float = Field(0.0, ge=0, lt=1, allow_inf_nan=False)
    noise: dict[str, float] = Field(default_factory=dict)
    seed: int = 0


class _Within:
    """The bridge file's Source seen from inside ``options:`` (for the scenario builder)."""

    def __init__(self, src, *prefix):
        self.src, self.prefix, self.path = src, prefix, src.path

    def where(self, *keys):
        return self.src.where(*self.prefix, *keys)


class EmulatedDriver(Driver):
    def __init__(self, options, config, source):
        super().__init__(options, config, source)
        self.opt = validate_options(EmulatedOptions, config, source)
        self.rng = random.Random(self.opt.seed)
        for k, v in self.opt.noise.items():
            if k not in self.opt.outputs:
                raise UserError(f"'{k}' is not an output of the emulated device",
                                source.where("options", "noise", k))
            if not (math.isfinite(v) and v >= 0):
                raise UserError(f"noise std must be >= 0, got {v}",
                                source.where("options", "noise", k))

    def open(self):
        src, opt = self.source, self.opt
        base = src.path.parent
        system = self.system = System()
        try:
            for name, spec in opt.components.items():
                system.add(name, make_component(name, spec, base, _Within(src, "options"),
                                                "emulated"))
            for i, item in enumerate(opt.connections):
                try:
                    system.connect(*connection_ends(item))
                except UserError as e:
                    raise UserError(e.message, src.where("options", "connections", i)) from None
            signals = {}
            for block in ("inputs", "outputs"):
                for dev, ref in getattr(opt, block).items():
                    here = src.where("options", block, dev)
                    if not dev.isidentifier():
                        raise UserError(f"device variable name '{dev}' must be an identifier", here)
                    try:
                        comp, var = system.variable(ref)
                    except UserError as e:
                        raise UserError(e.message, here) from None
                    want = "input" if block == "inputs" else "output"
                    if var.causality.value != want:
                        raise UserError(f"{ref} is {var.causality.value}, expected an {want}", here)
                    if block == "inputs" and system.source_of(comp, var.name) is not None:
                        raise UserError(f"{ref} is connected inside the emulated device", here)
                    signals.setdefault(block, []).append(
                        (Signal(dev, var.unit, var.min, var.max, var.description),
                         system.entries[comp].component, var.vr))
            self.ex = Execution(system, "gauss-seidel", opt.step, 0.0,
                                opt.step * round(1e7 / opt.step))
            self.ex.initialize()
        except BaseException:
            for e in system.entries.values():
                e.component.free()
            raise
        self._in = signals["inputs"]
        self._out = signals["outputs"]
        self._noise = [opt.noise.get(s.name, 0.0) for s, _, _ in self._out]
        self._queue: list[tuple[int, int, tuple]] = []   # (due_ns, order, values)
        self._order = 0
        self._effect = 0                                  # the latest write applied
        self._t0: int | None = None
        self.dropped = 0
        return [s for s, _, _ in self._in], [s for s, _, _ in self._out]

    def _advance(self, now_ns: int, values=None) -> None:
        """Run to ``now_ns``, applying the queued commands due by then (and ``values`` now)."""
        if self._t0 is None:
            self._t0 = now_ns
        while self._queue and self._queue[0][0] <= now_ns:
            due, order, queued = self._queue.pop(0)
            self._apply(due, queued)
            self._effect = max(self._effect, order)
        if values is not None:
            self._apply(now_ns, values)
        self._run_to(now_ns - self._t0)

    def _apply(self, due_ns: int, values) -> None:
        """``values`` as the input of the internal step ending at the first boundary >= due."""
        h = self.ex.base_ns
        boundary = -(-(due_ns - self._t0) // h) * h
        self._run_to(boundary - h)
        self._set(values)

    def _run_to(self, t_ns: int) -> None:
        """Step the internal system to the last boundary <= ``t_ns`` (ns after open)."""
        if t_ns >= self.ex.time_ns + self.ex.base_ns:
            r = self.ex.run(until=t_ns / 1e9)
            if r.status != "completed":
                raise RuntimeError(f"emulated device stopped: {r.error}")

    def _set(self, values) -> None:
        for (_, comp, vr), x in zip(self._in, values):
            comp.set_real([vr], [x])

    def read(self, now_ns):
        self._advance(now_ns)
        values = [comp.get_real([vr])[0] for _, comp, vr in self._out]
        if self.opt.drop and self.rng.random() < self.opt.drop:
            self.dropped += 1
            return None
        return [x + self.rng.gauss(0.0, s) if s else x for x, s in zip(values, self._noise)]

    def write(self, values, now_ns):
        jitter = self.rng.uniform(0.0, self.opt.jitter) if self.opt.jitter else 0.0
        delay = self.opt.latency + jitter
        self._order += 1
        bisect.insort(self._queue, (now_ns + round(delay * 1e9), self._order, tuple(values)))

    def safe(self, values, now_ns):
        self._queue = [c for c in self._queue if c[0] <= now_ns]   # the rest never arrives
        self._advance(now_ns, values)

    def in_effect(self):
        return self._effect

    def close(self):
        for e in self.system.entries.values():
            try:
                e.component.terminate()
                e.component.free()
            except Exception:  # noqa: BLE001 - closing anyway
                pass

    def stats(self):
        return {"dropped_samples": self.dropped, "simulated_s": self.ex.time}
