"""The sweep file schema (pydantic): a base scenario, what to vary, what to collect.

A parameter is named by its key path in the scenario file
(``components.ctrl.parameters.kp``, ``stop``, ``events[2].set``) or by the
shorthand ``ctrl.kp`` for a component parameter. Values are in the units of
the scenario key they replace (SI: s, N, m, rad/s ...).
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from ..scenario.schema import ExpectSpec


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid")


class MetricSpec(ExpectSpec):
    """A metric to collect, as in a scenario's ``expect:``; ``max``/``min`` are optional
    (without them the metric is collected and does not decide pass/fail)."""

    @model_validator(mode="after")
    def _bounds(self):          # replaces ExpectSpec's: no bound needed
        if self.window and not self.window[1] > self.window[0]:
            raise ValueError("window must be [start, end] with end > start")
        return self


class SampleSpec(_Spec):
    """``samples`` random draws (uniform in each ``[low, high]`` range) from a seeded
    generator; ``integer: true`` rounds each draw (for seeds and counts)."""
    samples: int = Field(ge=1)
    seed: int = 0
    ranges: dict[str, tuple[float, float]] = Field(min_length=1)
    integer: list[str] = Field(default_factory=list)

    @model_validator(mode="after")
    def _ranges(self):
        for k, (lo, hi) in self.ranges.items():
            if not lo <= hi:
                raise ValueError(f"range of {k}: low {lo} > high {hi}")
        for k in self.integer:
            if k not in self.ranges:
                raise ValueError(f"integer: '{k}' has no range")
        return self


class Sweep(_Spec):
    name: str | None = None
    description: str = ""
    scenario: str                       # the base scenario, relative to the sweep file
    set: dict[str, Any] = Field(default_factory=dict)   # the same change for every case
    grid: dict[str, list[Any]] | None = None            # every combination
    cases: list[dict[str, Any]] | None = None           # an explicit list
    random: SampleSpec | None = None
    latin_hypercube: SampleSpec | None = None
    metrics: list[MetricSpec] = Field(default_factory=list)   # besides the scenario's expect:
    timeout: float = Field(600.0, gt=0, allow_inf_nan=False)  # s of wall time per case
    record: bool = True                 # keep each case's recording

    @field_validator("grid")
    @classmethod
    def _grid(cls, v):
        for k, values in (v or {}).items():
            if not values:
                raise ValueError(f"grid: '{k}' has no values")
        return v

    @field_validator("cases")
    @classmethod
    def _cases(cls, v):
        if v is not None and not v:
            raise ValueError("cases: the list is empty")
        return v

    @model_validator(mode="after")
    def _one_design(self):
        given = [k for k in ("grid", "cases", "random", "latin_hypercube")
                 if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of grid, cases, random or latin_hypercube"
                             + (f" (got {', '.join(given)})" if given else ""))
        return self

    @property
    def design(self) -> str:
        return next(k for k in ("grid", "cases", "random", "latin_hypercube")
                    if getattr(self, k) is not None)
