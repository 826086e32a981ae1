"""Line break: that line's tension drops to zero, the others go on, no failure."""

import math

import pytest

from cosim import registry
from cosim.observers import read_recording
from cosim.scenario import run_scenario

from mooring_helpers import ROOT

SPREAD = ROOT / "scenarios" / "mooring" / "fpso_spread8.txt"
OUT = ["fx", "f_ref", "lines_broken"] + [f"T{i}" for i in range(1, 9)]


def _run(typ, break_at=None, line=3):
    c = registry.create(typ, "m", {"file": str(SPREAD), "scale": 1.0, "rho_ratio": 1.0})
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    rows = []
    for k in range(200):
        if k == break_at:
            c.break_line = line
        t = k * 0.1
        c.heave = 2.0 * math.sin(2 * math.pi * (t + 0.1) / 13.0)
        c.do_step(t, 0.1)
        rows.append(dict(zip(OUT, (getattr(c, o) for o in OUT))))
    c.free()
    return rows


@pytest.mark.parametrize("typ", ["moordyn_mooring", "catenary_mooring"])
def test_break_zeroes_that_line_and_keeps_the_others(typ):
    whole, broken = _run(typ), _run(typ, break_at=100)
    assert all(abs(r["fx"]) < 1e-3 * r["T1"] for r in whole)      # the spread balances
    for k, (a, b) in enumerate(zip(whole, broken)):
        if k < 100:
            assert a == b
            continue
        assert b["T3"] == 0.0 and b["lines_broken"] == 1.0
        for i in (1, 2, 4, 5, 6, 7, 8):          # prescribed motion: the others unchanged
            assert b[f"T{i}"] == pytest.approx(a[f"T{i}"], rel=1e-9)
        assert b["T1"] > 1.5e6
        # line 3 (heading 130 deg) pulled towards -x: without it the rest pull to +x
        assert b["fx"] > 3e5
        assert b["f_ref"] < a["f_ref"] - 1e6


def test_bad_break_line_is_an_error():
    with pytest.raises(ValueError, match=r"break_line must be 0 or a fairlead number 1..8"):
        registry.create("catenary_mooring", "m", {"file": str(SPREAD), "break_line": 9})


def test_break_on_a_condition_in_a_scenario(tmp_path):
    """A scenario event breaks line 1 when its tension first exceeds 6 N (model scale);
    the run completes and T1 is 0 from the next step on."""
    path = tmp_path / "s.yaml"
    path.write_text(f"""name: s
start: 0.0
stop: 3.0
base_step: 0.01
algorithm: gauss-seidel
order: [wave, mooring]
components:
  wave: {{type: wave_sine, parameters: {{amplitude: 0.057, period: 1.55, bias: 0.5}}}}
  mooring: {{type: moordyn_mooring, parameters: {{file: {SPREAD}}}}}
connections:
  - wave.heave -> mooring.heave
events:
  - {{when: "mooring.T1 > 6.0", target: mooring.break_line, set: 1}}
record:
  variables: [mooring.T1, mooring.T2, mooring.lines_broken]
""")
    s = run_scenario(path, tmp_path / "out", plot=False)
    assert s["status"] == "completed", s["error"]
    df = read_recording(tmp_path / "out")
    first = df.index[df["mooring.lines_broken"] == 1.0][0]
    assert df["mooring.T1"].iloc[first - 1] > 6.0
    assert (df["mooring.T1"].iloc[first:] == 0.0).all()
    assert (df["mooring.T2"].iloc[first:] > 3.0).all()
    assert df["time"].iloc[first] < 3.0
