"""Fixtures of the page tests: one headless chromium per module (Debian's /usr/bin/chromium,
driven by playwright). Without it (or without bokeh/playwright) the browser tests skip
with the reason, except under CI (env ``CI`` set), where they fail: CI installs them."""

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT / "tools" / "bench"))
sys.path.insert(0, str(Path(__file__).parent))


def need(condition: bool, reason: str) -> None:
    if not condition:
        if os.environ.get("CI"):
            pytest.fail(f"{reason} (CI installs it: .ci/run)")
        pytest.skip(reason)


def need_module(name: str, hint: str):
    try:
        return __import__(name)
    except ModuleNotFoundError:
        need(False, f"{name} is not installed ({hint})")


@pytest.fixture(scope="module")
def bokeh():
    return need_module("bokeh", 'pip install -e ".[ui]"')


@pytest.fixture(scope="module")
def browser(bokeh):
    from browser import CHROMIUM, launch
    need_module("playwright", 'pip install -e ".[test]"')
    need(os.path.exists(CHROMIUM), f"no browser at {CHROMIUM} (apt-get install chromium)")
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        b = launch(pw)
        yield b
        b.close()


@pytest.fixture
def page(browser):
    ctx = browser.new_context(viewport={"width": 1400, "height": 900})
    p = ctx.new_page()
    p.set_default_timeout(60000)
    yield p
    ctx.close()
