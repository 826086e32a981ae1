"""docs/figures/ui_live.png: the operator's page during a run (headless chromium).

Runs ``cosim run scenarios/case1_hil.yaml --ui`` (case 1 in real time with the emulated
rig behind a device proxy), opens the page, waits ``--at`` seconds of the run and
saves a screenshot once the page shows ``--at`` s of simulated time.

    python tools/figure_ui.py [--scenario scenarios/case1_hil.yaml] [--at 4] [-o docs/figures/ui_live.png]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))


def main() -> int:
    from playwright.sync_api import sync_playwright

    from browser import launch
    from cosim.bus.session import free_port
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "case1_hil.yaml"))
    ap.add_argument("--at", type=float, default=4.0, help="simulated s shown when the shot is taken")
    ap.add_argument("-o", "--output", default=str(ROOT / "docs" / "figures" / "ui_live.png"))
    a = ap.parse_args()
    port = free_port()
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", a.scenario, "--ui",
                                 "--ui-listen", f"127.0.0.1:{port}", "-o", tmp, "--no-plot",
                                 "--ui-linger", "1"], cwd=ROOT, stderr=subprocess.PIPE,
                                text=True)
        try:
            line = ""
            while "cosim ui: run" not in line:
                line = proc.stderr.readline()
                if not line:
                    print(f"cosim run ended ({proc.wait()}) before its page", file=sys.stderr)
                    return 1
            with sync_playwright() as pw:
                browser = launch(pw)
                page = browser.new_page(viewport={"width": 1400, "height": 900})
                page.goto(line.split(" on ", 1)[1].strip(), timeout=60000)
                page.wait_for_function(
                    "(() => { if (!window.Bokeh || !Bokeh.documents.length) return false;"
                    " const m = Bokeh.documents[0].get_model_by_name('telemetry');"
                    f" const t = m === null ? [] : m.data.time; return t[t.length - 1] >= {a.at};"
                    " })()", timeout=120000)
                page.screenshot(path=a.output)
                browser.close()
        finally:
            proc.wait(120)
    print(a.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
