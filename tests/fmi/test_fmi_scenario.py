"""scenarios/case1_fmu.yaml (vessel and winch as C FMUs) gives the native rig's results."""
import re
from pathlib import Path

import numpy as np

from cosim.observers import read_recording
from cosim.scenario import run_scenario

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "case1_fmu.yaml"


def test_case1_fmu_scenario_equals_native_run(tmp_path, fmu_dir):
    text = SCENARIO.read_text()
    assert "fmu: ../fmus/build/heave_vessel.fmu" in text and "fmu: ../fmus/build/motor_winch.fmu" in text
    fmu_yaml = tmp_path / "case1_fmu.yaml"          # the FMUs built by this test session
    fmu_yaml.write_text(text.replace("../fmus/build/", f"{fmu_dir}/"))
    native_yaml = tmp_path / "case1_native.yaml"
    native_yaml.write_text(re.sub(r"fmu: \S+/(\w+)\.fmu", r"type: \1", text))
    runs = {}
    for name, path in (("fmu", fmu_yaml), ("native", native_yaml)):
        summary = run_scenario(path, tmp_path / name, plot=False)
        assert summary["status"] == "completed", summary["error"]
        assert summary["passed"], summary["expectations"]
        runs[name] = read_recording(tmp_path / name)
    a, b = runs["fmu"], runs["native"]
    assert list(a.columns) == list(b.columns) and len(a) == 5001
    diff = np.abs(a.to_numpy() - b.to_numpy()).max()
    assert diff <= 1e-9, diff
