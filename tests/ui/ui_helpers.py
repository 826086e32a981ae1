"""Helpers of the page tests (a uniquely named module)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).parent
SCENARIO = HERE / "live_sine.yaml"
sys.path.insert(0, str(ROOT / "tests" / "bus"))
from bus_helpers import read_line_with, wait_for  # noqa: E402,F401


def cosim(*args) -> subprocess.Popen:
    """``cosim ARGS`` in a subprocess, stderr merged into stdout (read with read_line_with)."""
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def url_of(proc, timeout: float = 60.0) -> str:
    """The page address ``cosim ui``/``cosim run --ui`` prints at start."""
    line = read_line_with(proc, "cosim ui: ", timeout)
    assert " on http" in line, f"no page address printed (got {line!r})"
    return line.split(" on ", 1)[1].strip()


def wait_page(page, timeout_ms: int = 60000) -> None:
    """Until the page's Bokeh document is there."""
    page.wait_for_function("window.Bokeh !== undefined && Bokeh.documents.length > 0 && "
                           "Bokeh.documents[0].get_model_by_name('status') !== null",
                           timeout=timeout_ms)
