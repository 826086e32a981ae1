"""Bad input to the analysis commands: exit 2 with a located message, never a traceback
or an 'internal error' (exit 70)."""

import json
from pathlib import Path

import numpy as np
import pytest

from cosim.analysis.data import read_columns, read_csv_text
from cosim.errors import UserError

cli = pytest.importorskip("cosim.cli")


def _write(tmp_path, text, name="d.csv"):
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    return str(p)


def _run(capsys, argv):
    rc = cli.main(argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err and "internal error" not in err, err
    return rc, err


# -- data files ---------------------------------------------------------------------
def test_line_numbers_count_comment_and_blank_lines(tmp_path):
    # pandas skipped the comments and blank lines and reported line 4 for line 8
    p = _write(tmp_path, "# rig A\n# 2024\nu,y\n\n1,2\n2,4\n\n3,nan\n4,6\n")
    with pytest.raises(UserError, match="column 'y'") as ei:
        read_columns(p, ["u", "y"])
    assert ei.value.where == f"{p}:8"
    p = _write(tmp_path, "u,y\n# note\n1,2\n2,abc\n", "b.csv")
    with pytest.raises(UserError, match="non-numeric") as ei:
        read_columns(p, ["u", "y"])
    assert ei.value.where == f"{p}:4"


def test_row_with_extra_field_is_an_error_not_shifted_columns(tmp_path):
    # pandas took the first column as an index and shifted every value one column left
    p = _write(tmp_path, "time,u,y\n0,1,2,3\n0.1,2,3,4\n0.2,3,4,5\n")
    with pytest.raises(UserError, match="4 field") as ei:
        read_columns(p, ["u", "y"], time="time")
    assert ei.value.where == f"{p}:2"
    p = _write(tmp_path, "u,y\n1,2\n2\n3,4\n", "short.csv")
    with pytest.raises(UserError, match="1 field") as ei:
        read_columns(p, ["u", "y"])
    assert ei.value.where == f"{p}:3"


def test_duplicate_columns_binary_and_separator_hint(tmp_path):
    with pytest.raises(UserError, match="duplicate column name.*'u'"):
        read_columns(_write(tmp_path, "u,u,y\n1,2,3\n2,3,4\n"), ["u", "y"])
    p = _write(tmp_path, bytes(range(256)) * 4, "bin.csv")
    with pytest.raises(UserError, match="binary") as ei:
        read_columns(p, ["u"])
    assert ei.value.where == p and "\x00" not in str(ei.value)
    p = _write(tmp_path, "u,y\n1,2\n".encode() + b"\xff\xfe3,4\n", "latin.csv")
    with pytest.raises(UserError, match="UTF-8") as ei:
        read_columns(p, ["u"])
    assert ei.value.where == f"{p}:3"
    with pytest.raises(UserError, match="separated by ';'"):
        read_columns(_write(tmp_path, "u;y\n1;2\n2;3\n", "semi.csv"), ["u", "y"])
    with pytest.raises(UserError, match="is a directory"):
        read_columns(str(tmp_path), ["u"])


def test_csv_reader_keeps_values_and_lines(tmp_path):
    p = _write(tmp_path, "\ufeffu, y  # units: V, N\n1, 2\n\n3,4 # last\n")
    header, rows, lines = read_csv_text(p)
    assert header == ["u", "y"] and rows == [["1", "2"], ["3", "4"]] and lines == [2, 4]
    d = read_columns(p, ["u", "y"])
    assert np.allclose(d["y"], [2, 4])


# -- command line -------------------------------------------------------------------
@pytest.fixture
def motor_csv(tmp_path):
    t = np.arange(1, 101) * 1e-3
    w0 = np.where(t > 0.02, 10.0, 0.0)
    p = tmp_path / "motor.csv"
    np.savetxt(p, np.column_stack([t, w0, w0 * 0.9, w0 * 0.01]), delimiter=",",
               header="time,w0,w,i", comments="")
    return str(p)


@pytest.mark.parametrize("extra, where, what", [
    (["--shaft-ratio", "0"], "--shaft-ratio", "> 0"),          # was ZeroDivisionError
    (["--shaft-ratio=-43"], "--shaft-ratio", "> 0"),
    (["--target-model", "1,2,0"], "--target-model", "TP1 > 0"),  # was ZeroDivisionError
    (["--target-model=1,0.004,-0.01"], "--target-model", "TP1 > 0"),
    (["--input-unit", "furlong"], "--input-unit", "rad/s or rpm"),  # named --speed-unit
    (["--plot", "fit.txt"], "--plot", "unsupported figure format"),  # was ValueError
])
def test_identify_motor_bad_options(capsys, motor_csv, extra, where, what):
    rc, err = _run(capsys, ["identify", "motor", motor_csv,
                            "--fixed", "J_m=0.00213,kp=1,ki=10"] + extra)
    assert rc == 2 and err.startswith(f"error: {where}") and what in err


def test_plot_and_out_checked_before_the_work(capsys, tmp_path):
    rc, err = _run(capsys, ["tune", "lqr-pid", "--plot", str(tmp_path / "x.txt")])
    assert rc == 2 and "unsupported figure format .txt" in err
    # an unwritable --out used to fail with FileNotFoundError after the design
    rc, err = _run(capsys, ["tune", "observer", "--out", str(tmp_path / "no" / "k.json")])
    assert rc == 2 and err.startswith("error: --out") and "does not exist" in err
    rc, err = _run(capsys, ["tune", "observer", "--out", str(tmp_path)])
    assert rc == 2 and "is a directory" in err
    # tune controller: checked before the (long) optimization starts
    rc, err = _run(capsys, ["tune", "controller", str(tmp_path / "none.yaml"), "--out",
                            str(tmp_path / "no" / "g.yaml")])
    assert rc == 2 and err.startswith("error: --out")


def test_tune_bad_numbers(capsys, tmp_path):
    rc, err = _run(capsys, ["tune", "lqr-pid", "--load-inertia=-1"])
    assert rc == 2 and err.startswith("error: --load-inertia")
    rc, err = _run(capsys, ["tune", "lqr-pid", "--q", "nan,1,1"])
    assert rc == 2 and "finite" in err
    rc, err = _run(capsys, ["tune", "observer", "--omega", "0"])
    assert rc == 2 and err.startswith("error: --omega")
    rc, err = _run(capsys, ["tune", "observer", "--radius", "0"])
    assert rc == 2 and err.startswith("error: --radius")   # was named '--r'
    rc, err = _run(capsys, ["tune", "observer", "--method", "kalman", "--sample-time", "0"])
    assert rc == 2 and err.startswith("error: --sample-time")


def test_parameter_files_with_bad_values(capsys, tmp_path):
    p = _write(tmp_path, json.dumps({"k1": "abc"}), "p.json")
    rc, err = _run(capsys, ["tune", "observer", "--params", p])   # was ValueError
    assert rc == 2 and err.startswith(f"error: {p}:") and "'k1' must be a number" in err
    p = _write(tmp_path, "k1: [1, 2]\n", "p.yaml")
    rc, err = _run(capsys, ["tune", "observer", "--params", p])   # was TypeError
    assert rc == 2 and "'k1' must be a number" in err
    p = _write(tmp_path, bytes(range(256)), "p.bin")
    rc, err = _run(capsys, ["tune", "observer", "--params", p])   # was UnicodeDecodeError
    assert rc == 2 and "UTF-8" in err
    p = _write(tmp_path, json.dumps({"drive_kp": -5}), "kp.json")
    rc, err = _run(capsys, ["tune", "observer", "--params", p])
    assert rc == 2 and err.startswith(f"error: {p}:") and "drive_kp must be >= 0" in err
    m = {"R_a": 1.2, "K_E": 0.02, "K_f": 1e-6, "L_a": 2e-4, "K_T": 0.02, "J_m": 3e-6, "r": "x"}
    p = _write(tmp_path, json.dumps(m), "m.json")
    rc, err = _run(capsys, ["tune", "observer", "--motor", p])
    assert rc == 2 and "'r' must be a number" in err
    p = _write(tmp_path, "R_a: [1\n", "bad.yaml")
    rc, err = _run(capsys, ["tune", "lqr-pid", "--motor", p])
    assert rc == 2 and err.startswith(f"error: {p}:2:") and "\n" not in err.strip()
    rc, err = _run(capsys, ["tune", "lqr-pid", "--motor", str(tmp_path)])
    assert rc == 2 and "is a directory" in err


# -- magnitudes: fits are scale-free up to MAX_VALUE, beyond it a located refusal -------
def _line_csv(tmp_path, scale, name):
    u = np.linspace(-1.0, 1.0, 21) * scale
    rows = "\n".join(f"{float(a)!r},{float(3.0 * a + scale)!r}" for a in u)
    return _write(tmp_path, "voltage_mV,force_N\n" + rows + "\n", name)


def _step_csv(tmp_path, scale, name):
    t = np.arange(400) * 1e-3
    u = np.where((t // 0.05) % 2, 1.0, -1.0) * scale
    rows = "\n".join(f"{float(a)!r},{float(b)!r},{float(2 * b)!r}" for a, b in zip(t, u))  # w0 = 2 u_ai
    return _write(tmp_path, "time,u_ai,w0\n" + rows + "\n", name)


@pytest.mark.parametrize("scale", [1e-200, 1e50, 1e99])
def test_calibrate_and_identify_are_scale_free(tmp_path, capsys, scale):
    """f = 3 U + scale and w0 = 2 u_ai exactly: the fits find 3, scale and 2 at any
    magnitude (before: slope 4.46, R^2 0.68 at 1e99; slope 0 at 1e-200)."""
    rc = cli.main(["calibrate", "force-ring", _line_csv(tmp_path, scale, "c.csv"), "--json"])
    cal = json.loads(capsys.readouterr().out)
    assert rc == 0 and cal["slope"] == pytest.approx(3.0, rel=1e-9)
    assert cal["intercept"] == pytest.approx(scale, rel=1e-9) and cal["r2"] == pytest.approx(1.0)
    rc = cli.main(["identify", "p1z", _step_csv(tmp_path, scale, "p.csv"), "--json"])
    fit = json.loads(capsys.readouterr().out)
    assert rc == 0 and fit["Kp"] == pytest.approx(2.0, rel=1e-6) and fit["fit_percent"] > 99.9


def test_values_that_overflow_a_fit_are_refused_located(tmp_path, capsys):
    """Before: identify p1z exited 70 (NaN in least_squares), calibrate exit 0 with a
    meaningless fit."""
    p = _line_csv(tmp_path, 1e200, "c.csv")
    rc, err = _run(capsys, ["calibrate", "force-ring", p])
    assert rc == 2 and f"{p}:2: column 'voltage_mV' has a value -1e+200 beyond +-1e+100" in err
    p = _step_csv(tmp_path, 1e300, "p.csv")
    rc, err = _run(capsys, ["identify", "p1z", p])
    assert rc == 2 and f"{p}:2: column 'u_ai' has a value -1e+300 beyond" in err


def test_lqr_pid_refuses_a_zero_integral_weight(capsys):
    """q[0] = 0 leaves the integrator pole at 0; with these weights rounding put it at
    -9e-13 and the design was accepted (ki = 3e-18) although its own message forbids it."""
    from cosim.analysis import lqr_pid, motor_params
    with pytest.raises(UserError, match="integral state needs a weight > 0"):
        lqr_pid.design(motor_params.DATASHEET, q=(0.0, 1e-6, 0.0), r=1e-3)
    rc, err = _run(capsys, ["tune", "lqr-pid", "--q", "0,1e-6,0", "--r", "1e-3"])
    assert rc == 2 and "--q: the integral state needs a weight > 0" in err


@pytest.mark.parametrize("argv", [
    "tune observer --method kalman --measurement-noise -1",
    "tune observer --method kalman --measurement-noise nan",
    "tune controller S --stop 1e300", "tune controller S --stop nan",
    "tune controller S --overshoot nan", "tune controller S --max-saturation 2"])
def test_tool_options_refuse_non_finite_and_absurd_numbers(capsys, argv):
    """Before: accepted (exit 0 with NaN gains) or exit 70 (--stop 1e300)."""
    scenario = str(Path(__file__).resolve().parents[2] / "scenarios" / "case1_steps.yaml")
    args = [scenario if a == "S" else a for a in argv.split()]
    with pytest.raises(SystemExit) as e:
        cli.main(args)
    assert e.value.code == 2 and f"argument {args[-2]}: expected" in capsys.readouterr().err


@pytest.mark.parametrize("argv, option", [
    ("tune observer --method kalman --process-noise nan,1,1,1", "--process-noise"),
    ("tune controller S --window nan,1", "--window"),
    ("tune controller S --start kp=inf", "--start")])
def test_number_lists_refuse_non_finite_entries(capsys, argv, option):
    scenario = str(Path(__file__).resolve().parents[2] / "scenarios" / "case1_steps.yaml")
    rc, err = _run(capsys, [scenario if a == "S" else a for a in argv.split()])
    assert rc == 2 and f"error: {option}: expected" in err, err
