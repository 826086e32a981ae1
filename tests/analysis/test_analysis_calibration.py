"""Force-ring calibration: recovers a known line; runs on the shared real data."""

import json
import os

import numpy as np
import pytest

from cosim.analysis import calibration
from cosim.analysis.cli import main
from cosim.errors import UserError

SHARED = "/work/shared/reference/force_ring_calibration.csv"


def test_recovers_known_line_with_noise():
    rng = np.random.default_rng(3)
    u = np.linspace(-1500, -200, 40)  # mV
    slope, intercept, sigma = -0.0142, -3.5, 0.05
    f = slope * u + intercept + rng.normal(0, sigma, u.size)
    cal = calibration.fit_linear(u, f)
    # tolerance: 4 standard errors, and the stated errors must be honest
    assert abs(cal.slope - slope) < 4 * cal.slope_std
    assert abs(cal.intercept - intercept) < 4 * cal.intercept_std
    assert cal.slope_std < 1e-4 and cal.intercept_std < 0.1
    assert cal.r2 > 0.999
    assert np.allclose(cal.residuals, f - cal(u))
    assert cal.rms_residual == pytest.approx(sigma, rel=0.4)


def test_exact_line_r2_one():
    u = np.array([1.0, 2.0, 3.0])
    cal = calibration.fit_linear(u, 2 * u + 1)
    assert (cal.slope, cal.intercept) == pytest.approx((2.0, 1.0))
    assert cal.r2 == pytest.approx(1.0)


def test_constant_voltage_is_user_error():
    with pytest.raises(UserError, match="all voltages are equal"):
        calibration.fit_linear([1.0, 1.0, 1.0], [1.0, 2.0, 3.0])


@pytest.mark.skipif(not os.path.exists(SHARED), reason="shared reference data not present")
def test_shared_file_cli_json_matches_numpy(tmp_path, capsys):
    png = tmp_path / "cal.png"
    assert main(["calibrate", "force-ring", SHARED, "--json", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"slope", "intercept", "r2"}
    # independent oracle: numpy.polyfit on the same file
    data = np.genfromtxt(SHARED, delimiter=",", names=True)
    slope, intercept = np.polyfit(data["voltage_mV"], data["force_N"], 1)
    assert out["slope"] == pytest.approx(slope, rel=1e-9)
    assert out["intercept"] == pytest.approx(intercept, rel=1e-9)
    r = data["force_N"] - (slope * data["voltage_mV"] + intercept)
    r2 = 1 - (r @ r) / np.sum((data["force_N"] - data["force_N"].mean()) ** 2)
    assert out["r2"] == pytest.approx(r2, rel=1e-12)
    assert png.stat().st_size > 1000


def test_cli_missing_column_exit_2(tmp_path, capsys):
    p = tmp_path / "c.csv"
    p.write_text("mV,N\n1,2\n2,3\n3,4\n")
    assert main(["calibrate", "force-ring", str(p)]) == 2
    err = capsys.readouterr().err
    assert "missing columns 'voltage_mV', 'force_N'" in err and "mV, N" in err
    assert main(["calibrate", "force-ring", str(p), "--voltage-col", "mV",
                 "--force-col", "N", "--json"]) == 0
