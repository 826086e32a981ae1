"""``wave_sine``: the rig's wave generator (oscillator), the point the spring hangs from.

Position positive *downward* from the roof (MODELS.md section 4)::

    z(t) = bias + amplitude sin(2 pi t / period + phase)      [m], bias > amplitude

``heave`` is the same motion in the ship convention, positive *up* from the mean:
heave = -(z - bias) [m], heave_rate = -dz/dt [m/s].  This is what a mooring table and
the observer's heave measurement use.

Optional table source: ``file`` names a CSV file with columns ``time`` [s] and ``z``
[m] (positions, down); z is linearly interpolated, dz is the slope of the current
segment, and the ends are held.  (Generic signal sources live in :mod:`cosim.signals`.)

The sine is computed by the C kernel ``cosim/models/kernels/wave_sine.c`` (the component's
compiled step); the table source stays in Python (``compiled_step()`` is None).
"""

from __future__ import annotations

import bisect

from ..component import NativeComponent, Real, String
from ..registry import register
from . import kernels

#: the variables the kernel reads (tunable parameters) and writes, in its block order
_READS = ("amplitude", "bias")
_WRITES = ("z", "dz", "heave", "heave_rate")


@register
class WaveSine(kernels.Compiled, NativeComponent):
    """Oscillator heave z = bias + amplitude sin(2 pi t / period + phase) (down positive)."""

    type_name = "wave_sine"
    variables = [
        Real("amplitude", "parameter", 0.057, "m", "oscillation amplitude b", variability="tunable"),
        Real("period", "parameter", 1.55, "s", "oscillation period"),
        Real("bias", "parameter", 0.5, "m", "mean position a (down from roof)", variability="tunable"),
        Real("phase", "parameter", 0.0, "rad", "phase at t = 0"),
        String("file", start="", description="optional CSV (time [s], z [m]) instead of the sine "
               "(relative to the scenario file)"),
        Real("z", "output", 0.5, "m", "oscillator position (down from roof)"),
        Real("dz", "output", 0.0, "m/s", "oscillator velocity (down positive)"),
        Real("heave", "output", 0.0, "m", "heave, up positive from the mean: -(z - bias)"),
        Real("heave_rate", "output", 0.0, "m/s", "heave velocity, up positive"),
    ]

    def check_parameters(self):
        if not self.period > 0:
            raise ValueError(f"period must be > 0 s, got {self.period}")
        self._t = self._z = None
        if self.file:
            from .csvtable import read_numeric_columns
            (self._t, self._z), lines = read_numeric_columns(self.file, ("time", "z"))
            if len(self._t) < 2:
                raise ValueError(f"file: {self.file}: {len(self._t)} row(s), need at least 2")
            for k in range(1, len(self._t)):
                if not self._t[k] > self._t[k - 1]:
                    raise ValueError(f"file: {self.file}:{lines[k]}: 'time' must be strictly "
                                     f"increasing ({self._t[k]:g} s after {self._t[k - 1]:g} s)")

    def _eval_table(self, t):
        ts, zs = self._t, self._z
        i = bisect.bisect_right(ts, t)
        if i <= 0:
            return zs[0], 0.0
        if i >= len(ts):
            return zs[-1], 0.0
        slope = (zs[i] - zs[i - 1]) / (ts[i] - ts[i - 1])
        return zs[i - 1] + slope * (t - ts[i - 1]), slope

    def _set_table(self, t):
        self.z, self.dz = self._eval_table(t)
        self.heave = self.bias - self.z
        self.heave_rate = -self.dz

    def initialize(self):
        if self._t is not None:
            self._block = None
            self._set_table(self.time)
            return
        k = kernels.Kernel("cosim_wave_sine")
        k.ptr.period, k.ptr.phase = self.period, self.phase
        self._block = kernels.Block("cosim_wave_sine_cstep", k, _READS, _WRITES)
        self._block.call("cosim_wave_sine_eval", self.__dict__, self.time)

    def step(self, t, dt):
        self._set_table(t + dt)
