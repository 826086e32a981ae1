"""Scenarios: YAML schema, loader with located errors, builder, runner."""

from .builder import build
from .loader import load, parse
from .runner import run_scenario
from .schema import Scenario

__all__ = ["Scenario", "load", "parse", "build", "run_scenario"]
