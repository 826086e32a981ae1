"""Helpers shared by the bus tests (a uniquely named module: every test folder has a conftest)."""

import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def wait_for(cond, timeout=5.0, interval=0.02):
    """Poll ``cond()`` until true or ``timeout`` s; returns its last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(interval)
    return cond()
