"""Delay compensation inside the rig scenarios (case 1 and case 2 with a 20 ms loop delay
on the measured motion): the tracking error with the predictor is the undelayed
scenario's, and clearly below the uncompensated one's.  Oracle: the undelayed
scenarios (case1_lookup.yaml, case2_mass.yaml), same rig, noise seed and gains."""

import numpy as np
import pytest

from cosim.observers import read_recording
from cosim.scenario import run_scenario

from loops import ROOT


def rms_error(tmp_path, name, signal, reference, window):
    s = run_scenario(ROOT / "scenarios" / f"{name}.yaml", tmp_path / name, plot=False)
    assert s["exit_code"] == 0, (s.get("error"), s.get("expectations"))
    df = read_recording(tmp_path / name)
    m = (df.time >= window[0]) & (df.time <= window[1])
    return float(np.sqrt(np.mean((df[signal][m] - df[reference][m]) ** 2))), df[m]


@pytest.mark.parametrize("case,undelayed,reference,window", [
    ("case1", "case1_lookup", "truth.f_ref", (4.0, 20.0)),
    ("case2", "case2_mass", "ref.y", (15.0, 19.9)),
])
def test_prediction_brings_the_delayed_rig_back_to_the_undelayed_tracking(
        tmp_path, case, undelayed, reference, window):
    """Measured (RMS of true tension - force asked for without delay): case 1 0.106 N
    undelayed, 0.184 N with 20 ms, 0.106 N compensated (adaptive); case 2 0.0220 /
    0.0264 / 0.0220 N (fixed)."""
    ref0 = "mooring.f_ref" if case == "case1" else "ref.y"
    base, _ = rms_error(tmp_path, undelayed, "vessel.T", ref0, window)
    none, _ = rms_error(tmp_path, f"{case}_delay", "vessel.T", reference, window)
    comp, df = rms_error(tmp_path, f"{case}_delay_compensated", "vessel.T", reference, window)
    assert none > 1.15 * base                       # the delay does matter
    assert comp < base * 1.02                       # back to the undelayed loop
    assert none - comp > 0.8 * (none - base)        # most of the delay's error removed
    if case == "case1":                             # adaptive: tau from the estimator
        assert np.max(np.abs(df["est.delay"] - 0.020)) < 5e-4
