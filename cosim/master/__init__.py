"""The master: systems, algorithms, executions and clocks."""

from .clock import SimulationClock, WallClock
from .execution import Execution, RunResult
from .system import Connection, System, split_ref

__all__ = ["System", "Connection", "Execution", "RunResult", "SimulationClock",
           "WallClock", "split_ref"]
