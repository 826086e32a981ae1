"""The scenario file schema (pydantic). See docs/design.md for an example.

Every number is finite (no ``.nan``/``.inf``); times are seconds that integer
nanoseconds can hold (|t| <= MAX_SECONDS, the int64 range of FMI and libcosim),
steps at least 1 ns. Cross-references (signals, windows inside [start, stop])
are checked against the built system by :mod:`cosim.scenario.checks`.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator, model_validator

from ..events import parse_condition
from ..errors import UserError
from ..metrics import METRICS
from ..timebase import MAX_SECONDS



def _seconds(v: float) -> float:
    if not abs(v) <= MAX_SECONDS:
        raise ValueError(f"{v} s is not a time integer nanoseconds can hold "
                         f"(|t| <= {MAX_SECONDS:.4g} s)")
    return v


def _step(v: float) -> float:
    if not v >= 1e-9:
        raise ValueError(f"must be > 0 s and at least 1 ns, got {v}")
    return v


def _duration(v: float) -> float:
    if not v >= 0:
        raise ValueError(f"a duration must be >= 0 s, got {v}")
    return v


Seconds = Annotated[float, AfterValidator(_seconds)]
Step = Annotated[float, AfterValidator(_seconds), AfterValidator(_step)]
Duration = Annotated[float, AfterValidator(_seconds), AfterValidator(_duration)]
Window = tuple[Seconds, Seconds]


def _finite_value(value: Any) -> Any:
    """A parameter value with no NaN or infinite number in it (also inside lists)."""
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, str):      # '1e999' and 'inf' are strings to YAML, numbers to float()
            try:
                v = float(v)
            except ValueError:
                continue
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"{v} is not a finite number" + (f" (in {value!r})" if v is not value else ""))
        if isinstance(v, dict):
            stack += v.values()
        elif isinstance(v, (list, tuple)):
            stack += v
    return value


Parameter = Annotated[Any, AfterValidator(_finite_value)]


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True, allow_inf_nan=False)


class ComponentSpec(_Spec):
    type: str | None = None
    fmu: str | None = None
    parameters: dict[str, Parameter] = Field(default_factory=dict)
    step: Step | None = None
    remote: Union[bool, dict[str, Any], None] = None

    @field_validator("fmu")
    @classmethod
    def _fmu_path(cls, v):
        if v is not None and not v.strip():
            raise ValueError("give the path of an .fmu file (it is empty)")
        return v

    @model_validator(mode="after")
    def _one_source(self):
        if (self.type is None) == (self.fmu is None):
            raise ValueError("give exactly one of 'type' (a component type) or 'fmu' (a path)")
        return self


class ConnectionSpec(_Spec):
    src: str = Field(alias="from")
    dst: str = Field(alias="to")
    gain: float = 1.0
    offset: float = 0.0


class RecordSpec(_Spec):
    variables: list[str] | None = None
    decimation: int = Field(1, ge=1)
    format: Literal["parquet", "csv"] = "parquet"
    chunk_rows: int = Field(20000, ge=1)


class EventSpec(_Spec):
    target: str
    at: Seconds | None = None
    when: str | None = None
    set: float | None = None
    add: float | None = None
    ramp: float | None = None
    duration: Duration = 0.0

    @field_validator("when")
    @classmethod
    def _condition(cls, v):
        if v is not None:
            try:
                parse_condition(v)
            except UserError as e:
                raise ValueError(e.message) from None
        return v

    @model_validator(mode="after")
    def _one_action(self):
        given = [k for k in ("set", "add", "ramp") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of set, add or ramp")
        if (self.at is None) == (self.when is None):
            raise ValueError("give exactly one of 'at' (s) or 'when' (a condition)")
        return self


class ExpectSpec(_Spec):
    metric: Literal[METRICS]
    signal: str
    reference: str | float | None = None
    window: Window | None = None
    band: float = Field(0.02, gt=0)
    max: float | None = None
    min: float | None = None
    name: str | None = None

    @model_validator(mode="after")
    def _bounds(self):
        if self.max is None and self.min is None:
            raise ValueError("give a bound: max and/or min")
        if self.window and not self.window[1] > self.window[0]:
            raise ValueError("window must be [start, end] with end > start")
        return self


class PanelSpec(_Spec):
    title: str = ""
    ylabel: str = ""
    signals: list[str] = Field(default_factory=list)
    error: tuple[str, str] | None = None   # plots signal - reference
    labels: dict[str, str] = Field(default_factory=dict)


class PlotSpec(_Spec):
    title: str | None = None
    file: str = "figure.png"
    window: Window | None = None
    panels: list[PanelSpec]


class Scenario(_Spec):
    name: str | None = None
    description: str = ""
    start: Seconds = 0.0
    stop: Seconds
    base_step: Step
    algorithm: Literal["jacobi", "gauss-seidel"] = "gauss-seidel"
    order: list[str] | None = None
    extrapolation: Literal["none", "linear"] = "none"
    init_iterations: int = Field(1, ge=1, le=100_000)
    real_time: Union[bool, float] = False     # true or a speed factor: pace to the wall clock
    watchdog: Step | None = None    # s: a real-time step this late stops the run
    components: dict[str, ComponentSpec]
    connections: list[Union[str, ConnectionSpec]] = Field(default_factory=list)
    record: RecordSpec = Field(default_factory=RecordSpec)
    events: list[EventSpec] = Field(default_factory=list)
    expect: list[ExpectSpec] = Field(default_factory=list)
    plot: PlotSpec | None = None

    @field_validator("name")
    @classmethod
    def _plain_name(cls, v):
        if v is not None and (not v.strip() or v.strip(".") == "" or any(c in v for c in "/\\\0")):
            raise ValueError(f"give a plain name (it names the results folder), got {v!r}")
        return v

    @field_validator("real_time", mode="before")
    @classmethod
    def _speed(cls, v):
        if isinstance(v, bool):
            return v
        if not isinstance(v, (int, float)) or not 0 < v <= 1e6:
            raise ValueError(f"give true or a speed factor > 0 (x real time, at most 1e6), "
                             f"got {v!r}")
        return float(v)

    @model_validator(mode="after")
    def _times(self):
        if not self.stop > self.start:
            raise ValueError(f"stop ({self.stop} s) must be after start ({self.start} s)")
        if not self.components:
            raise ValueError("components: at least one component is needed")
        return self
