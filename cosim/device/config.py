"""The device bridge's configuration file (YAML), validated with located errors.

::

    device: rig              # the device's name on the bus
    rate: 500                # Hz, the bridge's own loop rate (samples out, commands in)
    watchdog: 0.05           # s: no command for this long -> the safe command, by itself
    safe: {u: 0.0}           # the safe command (inputs not named: 0)
    limits:                  # refused commands (latched safe state), cosim.safety.Limit
      u: {min: -10, max: 10, max_rate: 2000}
    driver: emulated         # or udp, or a third-party driver (entry point group
    options: {...}           #   cosim.device_drivers); options: the driver's own
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import (BaseModel, ConfigDict, Field, ValidationError, ValidationInfo,
                      field_validator, model_validator)

from ..errors import UserError
from ..scenario.loader import Source, load, validation_error



class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class LimitSpec(_Spec):
    min: float | None = Field(None, allow_inf_nan=False)
    max: float | None = Field(None, allow_inf_nan=False)
    max_rate: float | None = Field(None, gt=0, allow_inf_nan=False)

    @model_validator(mode="after")
    def _order(self):
        if self.min is not None and self.max is not None and not self.max > self.min:
            raise ValueError(f"max ({self.max}) must be above min ({self.min})")
        return self


class BridgeConfig(_Spec):
    device: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    rate: float = Field(gt=0, le=20000, allow_inf_nan=False)
    watchdog: float = Field(gt=0, le=60, allow_inf_nan=False)
    safe: dict[str, Annotated[float, Field(allow_inf_nan=False)]] = Field(default_factory=dict)
    limits: dict[str, LimitSpec] = Field(default_factory=dict)
    driver: str
    options: dict[str, Any] = Field(default_factory=dict)

    @field_validator("watchdog")
    @classmethod
    def _two_periods(cls, v, info: ValidationInfo):
        rate = info.data.get("rate")
        if rate and v * rate < 2:
            raise ValueError(f"watchdog {v} s is shorter than two periods of the bridge's "
                             f"loop at {rate:g} Hz")
        return v


def load_config(path) -> tuple[BridgeConfig, Source]:
    return load(path, BridgeConfig, "device bridge")


def validate_options(model: type[BaseModel], cfg: BridgeConfig, src: Source) -> Any:
    """The driver's ``options:`` validated as ``model``; errors located under ``options``."""
    try:
        return model.model_validate(cfg.options)
    except ValidationError as e:
        raise validation_error(e, src, ("options",)) from None


def check_names(cfg: BridgeConfig, src: Source, inputs: list[str]) -> None:
    """``safe:`` and ``limits:`` may only name inputs of the device."""
    for block in ("safe", "limits"):
        for k in getattr(cfg, block):
            if k not in inputs:
                raise UserError(f"'{k}' is not an input of device '{cfg.device}' (inputs: "
                                f"{', '.join(inputs) or 'none'})", src.where(block, k))
