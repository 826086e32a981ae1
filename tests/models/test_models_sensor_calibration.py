"""The force ring's default calibration is fitted from the shipped data, not typed in."""

import numpy as np
import pandas as pd
import pytest

from cosim.models.sensor import CALIBRATION_FILE
from cosim.registry import create


def test_default_calibration_is_the_least_squares_fit_of_the_shipped_data():
    d = pd.read_csv(CALIBRATION_FILE)
    slope_mv, intercept = np.polyfit(d["voltage_mV"], d["force_N"], 1)
    ring = create("force_ring", "ring")
    assert ring.slope == pytest.approx(slope_mv * 1000.0, rel=1e-12)
    assert ring.intercept == pytest.approx(intercept, rel=1e-12)


def test_other_calibration_file_and_explicit_override(tmp_path):
    f = tmp_path / "cal.csv"
    f.write_text("voltage_mV,force_N\n0,1\n100,3\n200,5\n")
    ring = create("force_ring", "ring", {"calibration_file": str(f)})
    assert ring.slope == pytest.approx(20.0) and ring.intercept == pytest.approx(1.0)
    ring = create("force_ring", "ring", {"slope": -10.0, "intercept": 2.0})
    assert (ring.slope, ring.intercept) == (-10.0, 2.0)
