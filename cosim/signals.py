"""Reference signal sources, as ordinary components with one output ``y``.

Each source defines ``signal(t)`` (t in s); its output after a step from t to
t + dt is ``signal(t + dt)``, and after initialization ``signal(start)``. Units
are whatever the consumer expects (the ``unit`` parameter is documentation).
"""

from __future__ import annotations

import bisect
import math
from pathlib import Path

from .component import NativeComponent, Real, String
from .errors import UserError
from .registry import register

INF = float("inf")


class Source(NativeComponent):
    variables = [Real("y", "output", 0.0, description="signal value")]

    def signal(self, t: float) -> float:
        raise NotImplementedError

    def initialize(self):
        self.y = self.signal(self.time)

    def step(self, t, dt):
        self.y = self.signal(t + dt)


@register
class Constant(Source):
    """y = value."""
    type_name = "constant"
    variables = [Real("value", "parameter", 0.0, variability="tunable")] + Source.variables

    def signal(self, t):
        return self.value


@register
class Step(Source):
    """y = initial before ``step_time`` (s), ``final`` from then on."""
    type_name = "step"
    variables = [Real("initial", "parameter", 0.0), Real("final", "parameter", 1.0),
                 Real("step_time", "parameter", 1.0, "s")] + Source.variables

    def signal(self, t):
        return self.final if t >= self.step_time - 1e-12 else self.initial


class _Sine:
    """bias + amplitude sin(2 pi t / period + phase), bias and amplitude change at given times."""

    def sine(self, t):
        bias = self.bias if t < self.bias_change_time - 1e-12 else self.bias_after
        amp = self.amplitude if t < self.amplitude_change_time - 1e-12 else self.amplitude_after
        return bias + amp * math.sin(2.0 * math.pi * t / self.period + self.phase)


_SINE_VARS = [
    Real("bias", "parameter", 0.0, variability="tunable"),
    Real("amplitude", "parameter", 1.0, variability="tunable"),
    Real("period", "parameter", 1.0, "s"),
    Real("phase", "parameter", 0.0, "rad"),
    Real("bias_change_time", "parameter", INF, "s", "time the bias becomes bias_after"),
    Real("bias_after", "parameter", 0.0),
    Real("amplitude_change_time", "parameter", INF, "s",
         "time the amplitude becomes amplitude_after"),
    Real("amplitude_after", "parameter", 0.0),
]


@register
class Sine(_Sine, Source):
    """Sine with bias and amplitude changes (``*_change_time``, ``*_after``)."""
    type_name = "sine"
    variables = _SINE_VARS + Source.variables

    def check_parameters(self):
        if not self.period > 0:
            raise ValueError(f"period must be > 0 s, got {self.period}")

    def signal(self, t):
        return self.sine(t)


@register
class SampledSine(_Sine, Source):
    """Piecewise constant: the sine sampled every ``sample_time`` s and held (zero-order hold)."""
    type_name = "zoh_sine"
    variables = _SINE_VARS + [Real("sample_time", "parameter", 0.1, "s")] + Source.variables

    def check_parameters(self):
        for key in ("period", "sample_time"):
            if not getattr(self, key) > 0:
                raise ValueError(f"{key} must be > 0 s, got {getattr(self, key)}")

    def signal(self, t):
        k = math.floor(t / self.sample_time + 1e-9)
        return self.sine(k * self.sample_time)


@register
class Table(Source):
    """Values from a CSV file: column ``time`` (s) and ``column``; linear or previous-value interpolation.

    Before the first and after the last time the end values are held.
    """
    type_name = "table"
    variables = [String("file", start="", description="CSV path (relative to the scenario)"),
                 String("column", start="y", description="value column"),
                 String("time_column", start="time"),
                 String("interpolation", start="linear", description="linear | previous"),
                 Real("scale", "parameter", 1.0), Real("offset", "parameter", 0.0)] + Source.variables

    def check_parameters(self):
        if self.interpolation not in ("linear", "previous"):
            raise ValueError(f"interpolation must be linear or previous, got '{self.interpolation}'")
        if not self.file:
            raise ValueError("parameter 'file' (a CSV path) is required")
        import pandas as pd
        path = Path(self.file)
        if not path.exists():
            raise UserError(f"table file {path} does not exist")
        try:
            df = pd.read_csv(path)
        except Exception as e:  # noqa: BLE001
            raise UserError(f"{path}: cannot read CSV: {e}") from None
        for col in (self.time_column, self.column):
            if col not in df.columns:
                raise UserError(f"{path}: no column '{col}' (columns: {', '.join(df.columns)})")
        t, y = df[self.time_column].astype(float).tolist(), df[self.column].astype(float).tolist()
        if len(t) < 1 or any(b < a for a, b in zip(t, t[1:])):
            raise UserError(f"{path}: column '{self.time_column}' must be non-empty and increasing")
        self._t, self._y = t, y

    def signal(self, t):
        ts, ys = self._t, self._y
        i = bisect.bisect_right(ts, t + 1e-12)
        if i == 0:
            v = ys[0]
        elif i >= len(ts):
            v = ys[-1]
        elif self.interpolation == "previous":
            v = ys[i - 1]
        else:
            t0, t1 = ts[i - 1], ts[i]
            v = ys[i - 1] + (ys[i] - ys[i - 1]) * (t - t0) / (t1 - t0)
        return v * self.scale + self.offset
