"""Headless Debian chromium driven by playwright, for the page's tests and tools.

Never ``playwright install`` (it downloads a browser): this uses the system's
``/usr/bin/chromium`` (``apt-get install chromium``; ``$COSIM_CHROMIUM`` overrides).
"""

from __future__ import annotations

import os

CHROMIUM = os.environ.get("COSIM_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def launch(playwright):
    """A headless chromium browser (close it when done)."""
    return playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)


def doc_value(page, name: str, attr: str = "text"):
    """``attr`` of the Bokeh model called ``name`` in the page's document."""
    return page.evaluate(
        f"(() => {{ const m = Bokeh.documents[0].get_model_by_name({name!r});"
        f" return m === null ? null : m[{attr!r}]; }})()")
