"""Simulation time as integer nanoseconds.

The master keeps time as ``int`` nanoseconds so that step arithmetic never drifts:
10**7 steps of 1 ms end exactly at 10 000 s. Floats (seconds) appear only at the
component boundary.
"""

from __future__ import annotations

from fractions import Fraction

NS_PER_S = 1_000_000_000
MAX_SECONDS = (2**63 - 1) / NS_PER_S    # s, ~292 years: the int64 ns range (FMI, libcosim)


def to_ns(seconds: float | int | str) -> int:
    """Seconds -> integer nanoseconds, rounded to the nearest nanosecond.

    Strings are parsed exactly (``"0.001"`` is exactly 1 000 000 ns), floats are
    rounded, so ``to_ns(0.1)`` is 100 000 000.
    """
    if isinstance(seconds, int):
        return seconds * NS_PER_S
    if isinstance(seconds, str):
        return int(round(Fraction(seconds) * NS_PER_S))
    return int(round(Fraction(seconds) * NS_PER_S))


def to_s(ns: int) -> float:
    """Integer nanoseconds -> seconds (float)."""
    return ns / NS_PER_S
