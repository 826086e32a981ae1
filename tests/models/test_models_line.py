"""The line is tension-only: it never pushes, it goes slack and re-engages without blow-up."""

import math

import pytest

from cosim import registry
from models_helpers import Loop, started


def slack_cycle(m, x0, l0, wave_amp):
    comps = {
        "wave": registry.create("wave_sine", "wave", {"amplitude": wave_amp, "period": 1.55}),
        "winch": registry.create("motor_winch", "winch", {"l_start": l0}),
        "vessel": registry.create("heave_vessel", "vessel", {"m": m, "x0": x0}),
    }
    wires = [("wave.z", "vessel.z_osc"), ("winch.l_w", "vessel.l_w"),
             ("winch.v_w", "vessel.v_w"), ("vessel.T", "winch.T")]
    loop = Loop(comps, wires, ["wave", "winch", "vessel"])
    w, v = comps["winch"], comps["vessel"]
    tensions, slack = [], []
    for k in range(3000):              # pay out 0.6 s, hold, wind in from 1.2 s
        w.u = -3.0 if k < 600 else (0.0 if k < 1200 else 2.0)
        loop.step(1e-3)
        tensions.append(v.T)
        slack.append(v.slack)
        assert math.isfinite(v.x) and math.isfinite(v.v) and math.isfinite(w.w)
    return tensions, slack, v


@pytest.mark.parametrize("m,x0,l0,amp", [(0.0, 0.8, 0.1, 0.057), (0.64, 1.0, 0.03, 0.0),
                                         (0.64, 1.0, 0.03, 0.057)])
def test_line_never_pushes_and_recovers_from_slack(m, x0, l0, amp):
    tensions, slack, v = slack_cycle(m, x0, l0, amp)
    assert min(tensions) >= 0.0                       # never pushes, at every step
    assert any(slack[600:1200])                       # it did go slack while paid out
    assert not any(slack[-300:])                      # and is taut again after winding in
    assert all(t == 0.0 for t, s in zip(tensions, slack) if s)
    assert max(tensions) < 200.0                      # re-engagement is an impact, not a blow-up
    assert tensions[-1] > 1.0


def test_tension_law_unit():
    v = started("heave_vessel", m=0.64, x0=1.0, k_line=1e4, c_line=10.0)
    assert v.tension(x=1.0, v=0.0, l_w=-0.001, v_w=0.0) == 0.0      # slack: no contact
    assert v.tension(x=1.0, v=0.0, l_w=-0.001, v_w=5.0) == 0.0      # even if closing fast
    assert v.tension(x=1.0, v=0.0, l_w=0.001, v_w=0.0) == pytest.approx(10.0)
    assert v.tension(x=1.0, v=3.0, l_w=0.001, v_w=0.0) == 0.0       # damper cannot push
    assert v.tension(x=1.0, v=0.0, l_w=0.001, v_w=0.1) == pytest.approx(11.0)


def test_case1_slack_places_junction_at_spring_natural_length():
    v = started("heave_vessel", inputs={"z_osc": 0.5, "l_w": -0.05})
    assert v.slack == 1.0 and v.T == 0.0
    assert v.x == pytest.approx(0.5 + 0.3)
