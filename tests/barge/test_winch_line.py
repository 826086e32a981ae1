"""``winch_line``: the tension-only spring-damper between a body point and a drum, by hand."""

import math

import pytest

from cosim import registry


def line(**params):
    c = registry.create("winch_line", "line", params)
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    return c


def test_starts_at_T0_and_follows_stretch_and_rate():
    c = line(k_line=50.0, c_line=2.0, T0=5.0, l=3.4, l_w=0.1)
    assert c.T == pytest.approx(5.0, abs=1e-12)           # l0 = 3.5 - 0.1 m
    c.l, c.l_w, c.l_rate, c.v_w = 3.45, 0.12, 0.1, -0.05  # stretch 0.17 m, rate 0.05 m/s
    c.do_step(0.0, 0.001)
    assert c.T == pytest.approx(50.0 * 0.17 + 2.0 * 0.05)
    assert c.slack == 0.0


def test_slack_line_does_not_push():
    c = line(k_line=50.0, c_line=2.0, l0=2.0, l=1.9)
    assert (c.T, c.slack) == (0.0, 1.0)                 # geometrically slack
    c.l, c.l_rate = 2.01, -1.0                            # taut, but the damper would push
    c.do_step(0.0, 0.001)
    assert (c.T, c.slack) == (0.0, 1.0)
    c.l_rate = 0.0
    c.do_step(0.001, 0.001)
    assert c.T == pytest.approx(0.5) and c.slack == 0.0


@pytest.mark.parametrize("key, value", [("k_line", 0.0), ("c_line", -1.0), ("T0", -2.0),
                                        ("l0", math.inf)])
def test_bad_parameters(key, value):
    with pytest.raises(ValueError, match=key):
        registry.create("winch_line", "line", {key: value})
