"""Scenarios: YAML schema, loader with located errors, builder, reference checks, runner."""

from .builder import build
from .loader import load, parse
from .runner import run_scenario, validate
from .schema import Scenario

__all__ = ["Scenario", "load", "parse", "build", "run_scenario", "validate"]
