"""Regression: every scenario in scenarios/ with expect: blocks runs and meets them.

This is what ``cosim test scenarios/`` checks, inside the test suite so CI's
pytest run covers it. Scenarios that load shipped FMUs get them built first.
"""

from pathlib import Path

import pytest
import yaml

from cosim.scenario import run_scenario

ROOT = Path(__file__).resolve().parents[1]
# real-time scenarios meet their expectations only where the machine holds real time:
# tests/hil/test_live.py runs them with checks that know when it did not
SCENARIOS = sorted(p for p in (ROOT / "scenarios").glob("*.yaml")
                   if (yaml.safe_load(p.read_text()) or {}).get("expect")
                   and not (yaml.safe_load(p.read_text()) or {}).get("real_time"))


@pytest.fixture(scope="session")
def shipped_fmus():
    from cosim.fmi.build import build_all
    build_all(regenerate=False)   # fmus/build/, where scenarios point


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_scenario_meets_its_expectations(path, tmp_path, request):
    if "fmus/build" in path.read_text():
        request.getfixturevalue("shipped_fmus")
    s = run_scenario(path, tmp_path, plot=False)
    assert s["status"] == "completed", s["error"]
    failed = [f"{o['name']} = {o['value']:.4g} (want {o['limit']})"
              for o in s["expectations"] if not o["passed"]]
    assert not failed, failed
    assert s["expectations"]


def test_there_are_regression_scenarios():
    names = {p.stem for p in SCENARIOS}
    assert {"case1_lookup", "case1_steps", "case1_bias_step", "case2_mass"} <= names
