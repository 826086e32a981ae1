"""``force_ring``: the force-ring load cell with its amplifier and the ADC.

Signal chain for the true force ``f`` [N] (tension positive) at each step::

    f_n   = f + bias + noise_std * N(0, 1)          (white, one sample per step, seeded)
    u     = (f_n - intercept) / slope               amplifier output [V]
    u_q   = quantization * round(u / quantization)  ADC (quantization = LSB [V]; 0: off)
    u_meas(t) = u_q(t - delay)                      pure delay, whole steps
    f_meas    = slope * u_meas + intercept          calibrated force [N]

Calibration f = slope U + intercept (MODELS.md section 7). ``slope`` and
``intercept`` default to NaN, meaning: fit them (:mod:`cosim.analysis.calibration`,
least squares) to ``calibration_file``, a CSV with columns ``voltage_mV`` and
``force_N``; empty means the rig's calibration data shipped in
``cosim/models/data/force_ring_calibration.csv``. The fitted slope is negative
(about -14.5 N/V): the amplifier output falls as the tension rises. Giving both
``slope`` and ``intercept`` skips the file.

Noise: numpy ``default_rng(seed)`` normal samples, drawn ahead in blocks of (at least) 4096
into the C kernel's buffer; the same seed gives the same sequence whatever the blocks.
The noise is per sample, so its spectral density depends on the step (sensor sampling)
rate.  The chain (noise, ADC, delay line) is the C kernel
``cosim/models/kernels/force_ring.c`` (the component's compiled step); the ADC rounds half
to even, as Python's ``round``.

Delay: ``delay_steps`` whole steps, or ``delay`` seconds rounded to whole steps of the
first step size (``prepare_step``'s, else the first step's; ``delay_steps`` wins if both
are set).  The outputs are declared
feed-through from ``f`` (they are, with no delay).
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

from ..component import Integer, NativeComponent, Real, String
from ..registry import register
from . import kernels

CALIBRATION_FILE = Path(__file__).parent / "data" / "force_ring_calibration.csv"


@lru_cache(maxsize=8)
def calibration(path: str = "") -> tuple[float, float]:
    """(slope N/V, intercept N) fitted to a calibration CSV (voltage_mV, force_N)."""
    from ..analysis.calibration import calibrate_file
    cal = calibrate_file(path or str(CALIBRATION_FILE))
    return cal.slope * 1000.0, cal.intercept


@register
class ForceRing(kernels.Compiled, NativeComponent):
    """Force ring: calibration, bias, white noise, quantization, delay."""

    type_name = "force_ring"
    variables = [
        Real("slope", "parameter", math.nan, "N/V", "calibration slope (NaN: from the file)"),
        Real("intercept", "parameter", math.nan, "N",
             "calibration intercept (NaN: from the file)"),
        String("calibration_file", start="",
               description="CSV voltage_mV,force_N (empty: the shipped rig calibration)"),
        Real("noise_std", "parameter", 0.0, "N", "white-noise std (per sample, in force)"),
        Real("bias", "parameter", 0.0, "N", "measurement bias (in force)", variability="tunable"),
        Real("quantization", "parameter", 0.0, "V", "ADC step (LSB); 0: none"),
        Real("delay", "parameter", 0.0, "s", "pure delay, rounded to whole steps"),
        Integer("delay_steps", start=0, description="pure delay in steps (overrides delay)"),
        Integer("seed", start=0, description="noise seed (numpy default_rng)"),
        Real("f", "input", 0.0, "N", "true force (tension positive)"),
        Real("u_meas", "output", 0.0, "V", "amplifier output after ADC and delay",
             depends_on=("f",)),
        Real("f_meas", "output", 0.0, "N", "calibrated measured force", depends_on=("f",)),
    ]

    def check_parameters(self):
        # a value filled from the file earlier is refilled (calibration_file may have been
        # set after creation, e.g. in an exported FMU); explicit values are kept
        filled = self.__dict__.get("_cal_filled") or {}
        todo = [k for k in ("slope", "intercept")
                if math.isnan(getattr(self, k)) or (k in filled and getattr(self, k) == filled[k])]
        self._cal_filled = {}
        if todo:
            slope, intercept = calibration(self.calibration_file)
            for k, v in (("slope", slope), ("intercept", intercept)):
                if k in todo:
                    setattr(self, k, v)
                    self._cal_filled[k] = v
        if self.slope == 0 or not math.isfinite(self.slope):
            raise ValueError(f"slope must be nonzero and finite, got {self.slope}")
        if not math.isfinite(self.intercept):
            raise ValueError(f"intercept must be finite, got {self.intercept}")
        for k in ("noise_std", "quantization", "delay", "delay_steps", "seed"):
            v = getattr(self, k)
            if not v >= 0 or v == math.inf:
                raise ValueError(f"{k} must be >= 0, got {v}")

    def initialize(self):
        import numpy as np
        self.check_parameters()   # parameters may have been set after creation
        self._rng = np.random.default_rng(self.seed)
        k = self._k = kernels.Kernel("cosim_force_ring")
        for name in ("slope", "intercept", "noise_std", "quantization"):
            setattr(k.ptr, name, getattr(self, name))
        self._sized = False                    # the delay line: on the first step (needs dt)
        self._left = 0                         # steps the kernel can take before _ready
        self._block = kernels.Block("cosim_force_ring_cstep", k, ("f", "bias"),
                                    ("u_meas", "f_meas"))
        self._block.call("cosim_force_ring_init", self.__dict__)   # noiseless initial value

    def _ready(self, dt, n_steps):
        """Size the delay line for steps of ``dt`` [s] (once; None: only if that needs no
        dt) and draw noise ahead so the kernel can take ``n_steps`` steps."""
        k = self._k.ptr
        if not self._sized and (dt is not None or not self.delay or self.delay_steps):
            n = self.delay_steps or int(round(self.delay / dt))
            if n > 0:
                self._k.attach("delay", [k.u0] * n)
                k.delay_n, k.delay_head = n, 0
            self._sized = True
        if self.noise_std > 0.0:
            have = k.noise_n - k.noise_pos
            if have < n_steps:
                import numpy as np
                ffi = kernels.ffi()
                old = ffi.unpack(k.noise + k.noise_pos, have) if have else []
                new = np.concatenate([old, self._rng.standard_normal(max(4096, n_steps - have))])
                self._k.attach("noise", len(new))
                ffi.memmove(k.noise, new, new.nbytes)
                k.noise_n, k.noise_pos = len(new), 0
        self._after_store()

    def _after_store(self):
        k = self._k.ptr
        self._left = (0 if not self._sized else k.noise_n - k.noise_pos if self.noise_std > 0.0
                      else math.inf)

    def _before_load(self, n_steps):
        self._ready(None, n_steps)

    def prepare_step(self, dt):
        """Size the delay line for steps of ``dt`` [s] now."""
        self._ready(dt, 1)

    def compiled_step(self):
        """None while the delay line waits for its step size (``delay`` in seconds before
        ``prepare_step``)."""
        self._ready(None, 1)
        return super().compiled_step() if self._sized else None

    def do_step(self, t, dt):
        d = self.__dict__
        if d["_left"] <= 0:
            self._ready(dt, 1)
        d["_left"] -= 1
        d["_block"].step(d, t, dt)
        d["time"] = t + dt
