"""The scenario file schema (pydantic). See docs/design.md for an example."""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from ..metrics import METRICS
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class ComponentSpec(_Spec):
    type: str | None = None
    fmu: str | None = None
    parameters: dict[str, Any] = Field(default_factory=dict)
    step: float | None = None
    sampled: bool = False                     # sample-and-hold at its step (a digital controller)
    computation_delay: Union[float, Literal["sample"], None] = None   # s, or one step; sampled only
    remote: Union[bool, dict[str, Any], None] = None
    proxy: dict[str, Any] | None = None       # a device behind a bridge (cosim.device)

    @model_validator(mode="after")
    def _one_source(self):
        if self.proxy is not None:
            if self.type or self.fmu or self.remote or self.parameters:
                raise ValueError("a proxy: component takes no type, fmu, remote or parameters "
                                 "(the device bridge's file has them)")
            return self
        if (self.type is None) == (self.fmu is None):
            raise ValueError("give exactly one of 'type' (a component type) or 'fmu' (a path)")
        if self.step is not None and not self.step > 0:
            raise ValueError(f"step must be > 0 s, got {self.step}")
        d = self.computation_delay
        if d is not None and not self.sampled:
            raise ValueError("computation_delay needs sampled: true")
        if d is not None and d != "sample" and not 0 <= d < 1e9:
            raise ValueError(f"computation_delay must be a finite time >= 0 s or 'sample', got {d}")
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
    at: float | None = None
    when: str | None = None
    set: float | None = None
    add: float | None = None
    ramp: float | None = None
    duration: float = 0.0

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
    window: tuple[float, float] | None = None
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
    window: tuple[float, float] | None = None
    panels: list[PanelSpec]


class RealtimeSpec(_Spec):
    """``realtime:``: pace to the wall clock (cosim.master.clock, cosim.master.hardening)."""
    speed: float = Field(1.0, gt=0, allow_inf_nan=False)
    overrun: Literal["catch-up", "skip", "abort"] = "catch-up"
    tolerance: float | None = Field(None, gt=0, allow_inf_nan=False)  # s; default 10 % of a step
    watchdog: float | None = Field(None, gt=0, allow_inf_nan=False)   # s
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
    min: float | None = Field(None, allow_inf_nan=False)
    max: float | None = Field(None, allow_inf_nan=False)
    max_rate: float | None = Field(None, gt=0, allow_inf_nan=False)
    max_line_tension: float | None = Field(None, allow_inf_nan=False)
    min_pretension: float | None = Field(None, allow_inf_nan=False)
    max_motor_speed: float | None = Field(None, allow_inf_nan=False)
    max_motor_current: float | None = Field(None, allow_inf_nan=False)
    max_command_rate: float | None = Field(None, gt=0, allow_inf_nan=False)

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
    start: float = 0.0
    stop: float
    base_step: float
    algorithm: Literal["jacobi", "gauss-seidel"] = "gauss-seidel"
    order: list[str] | None = None
    extrapolation: Literal["none", "linear"] = "none"
    init_iterations: int = Field(1, ge=1)
    real_time: Union[bool, float] = False     # true or a speed factor: pace to the wall clock
    watchdog: float | None = Field(None, gt=0)  # s: a real-time step this late stops the run
    realtime: RealtimeSpec | None = None        # the full form of real_time + watchdog
    safety: SafetySpec = Field(default_factory=SafetySpec)
    components: dict[str, ComponentSpec]
    connections: list[Union[str, ConnectionSpec]] = Field(default_factory=list)
    record: RecordSpec = Field(default_factory=RecordSpec)
    events: list[EventSpec] = Field(default_factory=list)
    expect: list[ExpectSpec] = Field(default_factory=list)
    plot: PlotSpec | None = None

    @field_validator("base_step")
    @classmethod
    def _positive(cls, v):
        if not v > 0:
            raise ValueError(f"base_step must be > 0 s, got {v}")
        return v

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
