"""The plugin through the main ``cosim`` CLI (cosim.cli loads cosim.analysis.cli)."""

import json

import numpy as np
import pytest

cli = pytest.importorskip("cosim.cli")


def test_commands_registered_and_exit_codes(tmp_path, capsys):
    p = tmp_path / "cal.csv"
    u = np.linspace(-1400, -250, 12)
    np.savetxt(p, np.column_stack([u, -0.0145 * u - 3.6]), delimiter=",",
               header="voltage_mV,force_N", comments="")
    assert cli.main(["calibrate", "force-ring", str(p), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["slope"] == pytest.approx(-0.0145) and out["r2"] == pytest.approx(1.0)
    assert cli.main(["tune", "lqr-pid", "--json"]) == 0
    assert set(json.loads(capsys.readouterr().out)) == {"ki", "kp", "kd", "poles"}
    # bad input: exit 2 with a located message, no traceback
    bad = tmp_path / "bad.csv"
    bad.write_text("voltage_mV,force_N\n-300,1\n-400,nan\n-500,3\n")
    assert cli.main(["calibrate", "force-ring", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {bad}:3:") and "Traceback" not in err
    assert cli.main(["identify", "p1z", str(tmp_path / "none.csv")]) == 2
    assert "data file not found" in capsys.readouterr().err
