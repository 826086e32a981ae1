"""scenarios/case1_fmu.yaml is case1_lookup.yaml with vessel and winch as C FMUs, and gives its results."""
import re
from pathlib import Path

import numpy as np
import yaml

from cosim.observers import read_recording
from cosim.scenario import run_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
FMU_LINE = re.compile(r"fmu: \.\./fmus/build/(\w+)\.fmu")


def _as_native(text: str) -> str:
    return FMU_LINE.sub(r"type: \1", text)


def test_case1_fmu_is_case1_lookup_with_the_plant_as_fmus():
    fmu_text = (SCENARIOS / "case1_fmu.yaml").read_text()
    assert sorted(FMU_LINE.findall(fmu_text)) == ["heave_vessel", "motor_winch"]
    ours = yaml.safe_load(_as_native(fmu_text))
    native = yaml.safe_load((SCENARIOS / "case1_lookup.yaml").read_text())
    for key in ("name", "description"):
        ours.pop(key), native.pop(key)
    ours["plot"].pop("title"), native["plot"].pop("title")
    assert ours == native


def test_case1_fmu_scenario_equals_native_run(tmp_path, fmu_dir):
    fmu_yaml = tmp_path / "case1_fmu.yaml"     # the FMUs this test session built
    fmu_yaml.write_text((SCENARIOS / "case1_fmu.yaml").read_text()
                        .replace("../fmus/build/", f"{fmu_dir}/"))
    runs = {}
    for name, path in (("fmu", fmu_yaml), ("native", SCENARIOS / "case1_lookup.yaml")):
        summary = run_scenario(path, tmp_path / name, plot=False)
        assert summary["status"] == "completed", summary["error"]
        assert summary["passed"], summary["expectations"]
        runs[name] = read_recording(tmp_path / name)
    a, b = runs["fmu"], runs["native"]
    assert list(a.columns) == list(b.columns) and len(a) == 20001
    diff = np.abs(a.to_numpy() - b.to_numpy()).max()
    assert diff <= 1e-9, diff
