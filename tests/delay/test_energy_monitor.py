"""The energy monitor flags a delay-destabilised loop before it diverges."""

import math

import pytest

from cosim import registry
from cosim.master import Execution
from cosim.safety import Limit

from loops import hybrid_order, hybrid_system, run

STIFF = {"k": 600.0, "c": 20.0}     # body c 4 + mooring c 20 < k tau = 24 N.s/m at 40 ms
MON = {"window": 2.0, "threshold": 2.0}
NAMES = ["body.x", "mon.energy_excess", "mon.alarm"]


def monitored(delay, stop=60.0):
    s = hybrid_system(delay, moor=STIFF, monitor=MON)
    return run(s, NAMES, stop=stop, order=hybrid_order(s))


def test_a_destabilising_delay_is_flagged_while_the_motion_is_still_small():
    """Measured: undelayed |x| <= 0.022 m; 40 ms delay: alarm at 3.4 s with |x| 0.034 m
    so far, |x| 0.97 m by 60 s."""
    ref = monitored(0.0, stop=20.0)
    assert ref["mon.energy_excess"].abs().max() < 1e-12     # same force: no excess
    x_ok = ref["body.x"].abs().max()
    df = monitored(0.04)
    alarm = df[df["mon.alarm"] > 0]
    t_alarm = float(alarm.time.iloc[0])
    before = df[df.time <= t_alarm]
    assert before["body.x"].abs().max() < 2 * x_ok          # still small when flagged
    assert df["body.x"].abs().max() > 20 * x_ok             # and it does diverge
    assert (df[df.time >= t_alarm]["mon.alarm"] == 1.0).all()   # latched


def test_a_tolerable_delay_stays_below_the_threshold():
    df = monitored(0.02)
    assert 0 < df["mon.energy_excess"].max() < MON["threshold"] / 4   # measured 0.26 J
    assert (df["mon.alarm"] == 0.0).all()


def test_the_alarm_as_a_safety_limit_stops_the_run_in_the_safe_state():
    s = hybrid_system(0.04, moor=STIFF, monitor=MON)
    ex = Execution(s, "gauss-seidel", base_step=1e-3, stop=60.0, order=hybrid_order(s),
                   limits=[Limit("mon.alarm", max=0.5)])
    r = ex.run()
    assert r.status == "safe_stop" and r.exit_code == 5
    assert r.t_end < 10.0 and r.faults[0]["source"] == "mon"


def test_excess_energy_against_a_hand_computed_sum():
    m = registry.create("energy_monitor", "m", {"window": 0.003})
    m.setup_experiment(0.0)
    m.enter_initialization_mode()
    m.exit_initialization_mode()
    ps = []
    for k, (fm, fr, v) in enumerate([(2, 1, 1), (3, 1, 2), (1, 1, 5), (0, 2, 1), (5, 0, -1)]):
        m.set({"f_meas": fm, "f_ref": fr, "v": v})
        m.do_step(k * 1e-3, 1e-3)
        ps.append((fm - fr) * v)
        assert m.get("power_excess") == ps[-1]
        assert m.get("energy_excess") == pytest.approx(sum(ps[-3:]) * 1e-3, abs=1e-15)
    m.set({"v": math.nan})
    m.do_step(5e-3, 1e-3)
    assert m.get("alarm") == 1.0                            # not finite: alarm
