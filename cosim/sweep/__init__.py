"""Sweeps and campaigns: many cases of one scenario run as Dask tasks, a results catalog."""

from .cases import Campaign, Case, expand, load
from .catalog import read_catalog
from .engine import run_case, run_sweep

__all__ = ["Campaign", "Case", "expand", "load", "read_catalog", "run_case", "run_sweep"]
