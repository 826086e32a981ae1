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


def _delay(v: Any) -> Any:
    """A computation delay: a time >= 0 s or ``"sample"`` (one step of the component)."""
    if v == "sample":
        return v
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v <= MAX_SECONDS:
        raise ValueError(f"a computation delay is a finite time >= 0 s or 'sample', got {v!r}")
    return float(v)


Delay = Annotated[Any, AfterValidator(_delay)]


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
    sampled: bool = False                     # sample-and-hold at its step (a digital controller)
    computation_delay: Delay = None           # s, or 'sample' (one step); sampled only
    remote: Union[bool, dict[str, Any], None] = None
    proxy: dict[str, Any] | None = None       # a device behind a bridge (cosim.device)

    @field_validator("fmu")
    @classmethod
    def _fmu_path(cls, v):
        if v is not None and not v.strip():
            raise ValueError("give the path of an .fmu file (it is empty)")
        return v

    @model_validator(mode="after")
    def _one_source(self):
        if self.proxy is not None:
            if self.type or self.fmu or self.remote or self.parameters:
                raise ValueError("a proxy: component takes no type, fmu, remote or parameters "
                                 "(the device bridge's file has them)")
            return self
        if (self.type is None) == (self.fmu is None):
            raise ValueError("give exactly one of 'type' (a component type) or 'fmu' (a path)")
        if self.computation_delay is not None and not self.sampled:
            raise ValueError("computation_delay needs sampled: true")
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


class RealtimeSpec(_Spec):
    """``realtime:``: pace to the wall clock (cosim.master.clock, cosim.master.hardening)."""
    speed: float = Field(1.0, gt=0, le=1e6)
    overrun: Literal["catch-up", "skip", "abort"] = "catch-up"
    tolerance: Step | None = None      # s; default 10 % of a step
    watchdog: Step | None = None       # s
    priority: int | None = Field(None, ge=1, le=99)     # real-time scheduling priority
    scheduler: Literal["fifo", "rr"] = "fifo"
    lock_memory: bool = False
    cpus: list[Annotated[int, Field(ge=0)]] | None = Field(None, min_length=1)
    freeze_gc: bool = False


_LIMIT_NAMES = ("max_line_tension", "min_pretension", "max_motor_speed", "max_motor_current",
                "max_command_rate")


class LimitSpec(_Spec):
    """One safety limit: ``signal`` and min/max/max_rate, or one named form (cosim.safety)."""
    signal: str
    min: float | None = None
    max: float | None = None
    max_rate: float | None = Field(None, gt=0)
    max_line_tension: float | None = None
    min_pretension: float | None = None
    max_motor_speed: float | None = None
    max_motor_current: float | None = None
    max_command_rate: float | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _bounds(self):
        named = [k for k in _LIMIT_NAMES if getattr(self, k) is not None]
        plain = [k for k in ("min", "max", "max_rate") if getattr(self, k) is not None]
        if len(named) > 1 or (named and plain):
            raise ValueError(f"give one named limit ({', '.join(named)}) or min/max/max_rate, "
                             "not several")
        if not named and not plain:
            raise ValueError("give a bound: min, max, max_rate or one of "
                             + ", ".join(_LIMIT_NAMES))
        if self.min is not None and self.max is not None and not self.min < self.max:
            raise ValueError(f"min ({self.min}) must be below max ({self.max})")
        return self


class SafetySpec(_Spec):
    """``safety:``: the run's fault policy and the limits the master checks every step."""
    policy: Literal["abort", "degraded"] = "abort"
    policies: dict[str, Literal["abort", "degraded"]] = Field(default_factory=dict)
    limits: list[LimitSpec] = Field(default_factory=list)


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
    fused: bool = True       # compiled components stepped in chunks in one C call (master.fused)
    real_time: Union[bool, float] = False     # true or a speed factor: pace to the wall clock
    watchdog: Step | None = None    # s: a real-time step this late stops the run
    realtime: RealtimeSpec | None = None        # the full form of real_time + watchdog
    safety: SafetySpec = Field(default_factory=SafetySpec)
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
        if self.realtime is not None and (self.real_time or self.watchdog is not None):
            raise ValueError("give either realtime: {...} or the short real_time/watchdog "
                             "keys, not both")
        return self
