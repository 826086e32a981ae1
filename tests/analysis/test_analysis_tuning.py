"""tune controller: the tuned gains beat a poor start on a small case-1 scenario."""

import json
import math
from pathlib import Path

import pytest

pytest.importorskip("cosim.models.controller")
from cosim.analysis import tuning  # noqa: E402
from cosim.analysis.cli import main  # noqa: E402
from cosim.errors import UserError  # noqa: E402

SCEN = str(Path(__file__).parent / "data" / "case1_step.yaml")


def test_prepare_reads_controller_signals_windows():
    s = tuning.prepare(SCEN)
    assert s.controller == "ctrl" and s.gains == ["kp", "ki"]  # kd = 0 in the scenario: kept
    assert (s.signal, s.reference) == ("vessel.T", "ref.y")
    assert s.windows == [(0.3, 1.2)] and s.u_max == 10.0
    s = tuning.prepare(SCEN, stop=0.8, gains=["kp", "ki", "kd"])
    assert s.windows == [(0.3, 0.8)] and s.full_windows == [(0.3, 1.2)]


def test_tuned_beats_untuned(tmp_path):
    s = tuning.prepare(SCEN, stop=0.9)
    res = tuning.tune(s, objective="itae", overshoot_max=20.0, budget=18)
    b, a = res.metrics_before, res.metrics_after
    assert a["status"] == "completed"
    assert a["itae"] < 0.5 * b["itae"]
    assert a["overshoot"] <= 20.0 + 1e-9 or a["overshoot"] < b["overshoot"]
    assert a["rms_error"] < b["rms_error"]
    assert res.runs <= 18 + 2
    assert res.gains_after["kd"] == 0.0  # not tuned, kept
    # the limit is the controller's own: never above u_max
    tuning.write_out(str(tmp_path / "t.yaml"), res)
    tuning.plot_before_after(str(tmp_path / "t.png"), res)
    assert (tmp_path / "t.png").stat().st_size > 1000


def test_cli_settling_objective_json(tmp_path, capsys):
    out = tmp_path / "g.json"
    rc = main(["tune", "controller", SCEN, "--objective", "settling", "--budget", "10",
               "--stop", "0.9", "--json", "--out", str(out)])
    assert rc == 0
    j = json.loads(capsys.readouterr().out)
    before = j["metrics_before"]["settling_time"]  # null: never settled (inf)
    after = j["metrics_after"]["settling_time"]
    assert after is not None and (before is None or after < before)
    assert json.loads(out.read_text())["gains_after"] == j["gains_after"]


def test_errors(tmp_path, capsys):
    assert main(["tune", "controller", str(tmp_path / "nope.yaml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    with pytest.raises(UserError, match="no parameter"):
        tuning.prepare(SCEN, gains=["kp", "kx"])
    with pytest.raises(UserError, match="no parameter.*kz"):
        tuning.prepare(SCEN, start={"kz": 1.0})
    s = tuning.prepare(SCEN, start={"kp": 0.3, "tu_filter": 0.01}, gains=["kp", "tu_filter"])
    assert s.start["kp"] == 0.3 and s.start["tu_filter"] == 0.01 and s.start["ki"] == 2.0
    assert main(["tune", "controller", SCEN, "--start", "kp"]) == 2
    assert "NAME=NUMBER" in capsys.readouterr().err
    with pytest.raises(UserError, match="ends before every metric window"):
        tuning.prepare(SCEN, stop=0.2)
    text = Path(SCEN).read_text().replace("expect:", "expect_off:").split("expect_off:")[0]
    p = tmp_path / "noexp.yaml"
    p.write_text(text)
    with pytest.raises(UserError, match="give --signal and --reference"):
        tuning.prepare(str(p))
    s = tuning.prepare(str(p), signal="vessel.T", reference="ref.y")
    assert s.windows == [(0.0, 1.2)]
    bad = tuning.prepare(str(p), signal="vessel.nothing", reference="ref.y")
    with pytest.raises(UserError, match="vessel.nothing"):
        tuning.run_with_gains(bad, {"kp": 1.0})
    assert math.isinf(tuning.evaluate(s, None, "failed")["itae"])


def test_reference_jump_at_window_edge_is_not_counted():
    import numpy as np
    t = np.arange(0, 1.001, 0.001)
    r = np.where(t < 0.2, 1.0, 2.0)
    r[-1] = 3.0  # the next step lands on the window's last sample
    y = np.where(t < 0.2, 1.0, 2.0 - np.exp(-(t - 0.2) / 0.02))
    tw, yw, rw = tuning._drop_edge_jump(t, y, r)
    assert tw[-1] < 1.0 and rw[-1] == 2.0
    from cosim import metrics
    assert metrics.settling_time(tw, yw, rw) == pytest.approx(0.02 * np.log(50), abs=2e-3)
