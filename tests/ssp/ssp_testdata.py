"""Paths of the system-file tests (a uniquely named module: tests/*/conftest.py clash)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CASE1 = ROOT / "scenarios" / "case1_lookup.yaml"
DATA = Path(__file__).parent / "data"
LAG = ROOT / "fmus" / "build" / "lag.fmu"
