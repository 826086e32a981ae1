"""Frequency and sampling analysis against hand-derived single-DOF cases and an
independent scipy.signal computation of the same state space."""

import json
import math

import numpy as np
import pytest
import scipy.linalg
from scipy import signal

from cosim import cli
from cosim.models.barge import VesselMatrices
from cosim.models.frequency import analyze, dc_gain, modes
from cosim.scaling import Froude


def sdof(m, d, k, wave_period=None):
    return VesselMatrices(np.array([[m]]), np.array([[d]]), np.array([[k]]), (False,),
                          wave_period, ("q",))


def test_single_dof_oscillator_by_hand():
    """m v' + d v + k q = f: H(s) = s / (m s^2 + d s + k), peak 1/d at omega_n, upper
    half-power point d/(2m) + sqrt(d^2/(4m^2) + k/m), zeta = d / (2 sqrt(k m))."""
    m, d, k = 2.0, 0.6, 50.0
    res = analyze(sdof(m, d, k), Froude(1.0), safety_factor=10.0)
    (c,) = res["channels"]
    wn = math.sqrt(k / m)
    assert c["dc_gain"] == 0.0
    assert c["peak_gain"] == pytest.approx(1 / d, rel=1e-9)
    assert c["peak_rad_s"] == pytest.approx(wn, rel=1e-5)
    upper = d / (2 * m) + math.sqrt(d * d / (4 * m * m) + k / m)
    assert c["bandwidth_rad_s"] == pytest.approx(upper, rel=1e-9)
    (mode,) = res["modes"]
    assert mode["kind"] == "oscillatory"
    assert mode["omega_n_rad_s"] == pytest.approx(wn, rel=1e-12)
    assert mode["zeta"] == pytest.approx(d / (2 * math.sqrt(k * m)), rel=1e-12)
    # the highest frequency to resolve is the bandwidth, in Hz (divided by 2 pi)
    assert res["sampling_hz"] == pytest.approx(10 * 2 * upper / (2 * math.pi), rel=1e-9)


def test_single_dof_damper_mass_by_hand():
    """No restoring: H(s) = 1 / (m s + d), DC gain 1/d, bandwidth d/m, a rigid and a
    real mode; the wave frequency then sets the sampling rate."""
    m, d = 4.0, 2.0
    res = analyze(sdof(m, d, 0.0, wave_period=2.0), Froude(1.0), safety_factor=5.0)
    (c,) = res["channels"]
    assert c["dc_gain"] == pytest.approx(1 / d, rel=1e-12)
    assert c["bandwidth_rad_s"] == pytest.approx(d / m, rel=1e-9)
    assert [x["kind"] for x in res["modes"]] == ["rigid", "real"]
    assert res["modes"][1]["omega_n_rad_s"] == pytest.approx(d / m)
    assert res["sampling_hz"] == pytest.approx(5 * 2 * 0.5)     # 1 / (2 s) = 0.5 Hz


@pytest.mark.filterwarnings("ignore:Badly conditioned filter coefficients")
@pytest.mark.parametrize("scale", [1.0, 70.0])
def test_barge_against_scipy_signal(scale):
    froude = Froude(scale, 1.026)
    full = VesselMatrices.barge()
    mats = full if scale == 1 else full.to_model(froude)
    res = analyze(full, froude)
    a, b = mats.state_space()
    c = np.hstack([np.zeros((3, 3)), np.eye(3)])
    ss = signal.StateSpace(a, b, c, np.zeros((3, 3)))
    poles = scipy.linalg.eigvals(ss.A)
    w_grid = np.logspace(-4, 3, 20000) * math.sqrt(70 / scale) / 70
    eye = np.eye(6)

    def resolvent(w):        # first-order form C (jw I - A)^-1 B, not the code's M, D, G
        return c @ np.linalg.solve(1j * w * eye - ss.A, ss.B)
    hs = np.array([resolvent(w) for w in w_grid])
    names_in, names_out = ["X", "Z", "M"], ["vx", "vz", "omega"]
    for ch in res["channels"]:
        j, i = names_in.index(ch["input"]), names_out.index(ch["output"])
        h = hs[:, i, j]
        assert ch["peak_gain"] == pytest.approx(np.abs(h).max(), rel=1e-4)
        hb = resolvent(ch["bandwidth_rad_s"])[i, j]
        assert abs(hb) == pytest.approx(ch["peak_gain"] / math.sqrt(2), rel=1e-7)
        # beyond the bandwidth the response stays below the half-power level
        beyond = w_grid > ch["bandwidth_rad_s"] * 1.001
        assert np.all(np.abs(h[beyond]) < ch["peak_gain"] / math.sqrt(2))
        h0 = resolvent(1e-9 * w_grid[0])[i, j]
        assert ch["dc_gain"] == pytest.approx(h0.real, rel=1e-6, abs=1e-6 * ch["peak_gain"])
        if scale == 70 and i == j:
            # scipy.signal's own frequency response (via its transfer function, well
            # conditioned at model scale only) of the direct channels
            siso = signal.StateSpace(a, b[:, [j]], c[[i], :], [[0.0]])
            _, hsig = signal.freqresp(siso, w=[ch["bandwidth_rad_s"], ch["peak_rad_s"] or 1e-6])
            assert np.abs(hsig) == pytest.approx(
                [ch["peak_gain"] / math.sqrt(2), ch["peak_gain"]], rel=1e-6)
    osc = sorted(abs(p) for p in poles if p.imag > 1e-9)
    got = [m["omega_n_rad_s"] for m in res["modes"] if m["kind"] == "oscillatory"]
    np.testing.assert_allclose(got, osc, rtol=1e-12)
    # Froude: model-scale frequencies are full-scale ones times sqrt(lambda)
    if scale == 70:
        full_res = analyze(full, Froude(1.0))
        assert res["sampling_hz"] == pytest.approx(full_res["sampling_hz"] * math.sqrt(70))


def test_dc_gain_of_free_surge_is_inverse_damping():
    mats = VesselMatrices.barge()
    g = dc_gain(mats)
    assert g[0, 0] == pytest.approx(1 / mats.D[0, 0], rel=1e-12)
    assert np.count_nonzero(np.abs(g) > 1e-15) == 1
    assert [m["kind"] for m in modes(mats)] == ["rigid", "real", "oscillatory", "oscillatory"]


def test_cli_json_keys_and_yaml_spec(tmp_path, capsys):
    assert cli.main(["analyze", "frequency", "barge_3dof", "--scale", "70", "--json",
                     "--plot", str(tmp_path / "bode.png")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"channels", "modes", "sampling_hz"} <= set(out)
    assert set(out["channels"][0]) >= {"input", "output", "dc_gain", "bandwidth_rad_s"}
    assert len(out["channels"]) == 9 and (tmp_path / "bode.png").stat().st_size > 0
    spec = tmp_path / "sdof.yaml"
    spec.write_text("M: [[2.0]]\nD: [[0.6]]\nG: [[50.0]]\nrotational: [false]\n")
    assert cli.main(["analyze", "frequency", str(spec), "--json"]) == 0
    (ch,) = json.loads(capsys.readouterr().out)["channels"]
    assert ch["peak_gain"] == pytest.approx(1 / 0.6)


@pytest.mark.parametrize("text, where", [
    ("M: [[1, 2]]\nD: [[1]]\nG: [[1]]\n", ": M"),
    ("M: [[1]]\nG: [[1]]\n", "missing matrix 'D'"),
    ("M: [[1]]\nD: [[1]]\nG: [[1]]\n", ": rotational"),
    ("- 1\n", "expected a mapping"),
])
def test_cli_bad_spec_is_located(tmp_path, capsys, text, where):
    spec = tmp_path / "bad.yaml"
    spec.write_text(text)
    assert cli.main(["analyze", "frequency", str(spec)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {spec}") and where in err and "Traceback" not in err


def test_scale_cli_both_ways(capsys):
    assert cli.main(["scale", "--scale", "70", "--quantity", "force", "--full", "4.8e6",
                     "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["factor"] == pytest.approx(1.026 * 70 ** 3)
    assert out["model"] == pytest.approx(4.8e6 / (1.026 * 70 ** 3))
    assert out["full"] == 4.8e6
    assert cli.main(["scale", "--scale", "70", "--quantity", "time", "--model", "1.55",
                     "--json", "--rho-ratio", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["full"] == pytest.approx(1.55 * math.sqrt(70))
    assert cli.main(["scale", "--scale", "70", "--unit", "A", "--model", "1"]) == 2
    assert capsys.readouterr().err.startswith("error: --unit:")


def test_cli_scenario_component_takes_its_scale(capsys):
    from pathlib import Path
    scen = Path(__file__).parents[2] / "scenarios" / "barge3dof_winches.yaml"
    assert cli.main(["analyze", "frequency", str(scen), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["scale"] == 70.0
    assert out["sampling_hz"] == pytest.approx(
        analyze(VesselMatrices.barge(), Froude(70.0, 1.026))["sampling_hz"])
    assert cli.main(["analyze", "frequency", str(scen), "--component", "alloc"]) == 2
    assert "no barge_3dof component 'alloc'" in capsys.readouterr().err
    case1 = scen.parent / "case1_steps.yaml"
    assert cli.main(["analyze", "frequency", str(case1)]) == 2
    assert "no barge_3dof component" in capsys.readouterr().err
