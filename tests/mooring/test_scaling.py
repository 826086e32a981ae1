"""Froude scaling against the textbook table (e.g. Chakrabarti, Offshore Structure
Modeling, table 7.1; ITTC 7.5-02-07-03.1): full / model for lambda and rho_ratio."""

import math

import pytest

from cosim.scaling import Froude

LAM, RHO = 70.0, 1.025

# unit, textbook exponent of lambda, exponent of rho_ratio
TEXTBOOK = [
    ("m", 1.0, 0), ("m2", 2.0, 0), ("m3", 3.0, 0), ("rad", 0.0, 0), ("deg", 0.0, 0),
    ("s", 0.5, 0), ("Hz", -0.5, 0), ("rad/s", -0.5, 0),
    ("m/s", 0.5, 0), ("m/s2", 0.0, 0), ("kg", 3.0, 1), ("N", 3.0, 1), ("kN", 3.0, 1),
    ("N.m", 4.0, 1), ("W", 3.5, 1), ("Pa", 1.0, 1), ("N/m", 2.0, 1), ("N.s/m", 2.5, 1),
    ("kg.m2", 5.0, 1),
]


@pytest.mark.parametrize("unit, a, b", TEXTBOOK)
def test_factor_matches_textbook(unit, a, b):
    assert Froude(LAM, RHO).factor(unit) == pytest.approx(LAM ** a * RHO ** b, rel=1e-12)


def test_named_factors_and_round_trip():
    f = Froude(LAM, RHO)
    assert (f.length, f.time, f.velocity) == pytest.approx((70.0, math.sqrt(70), math.sqrt(70)))
    assert f.force == pytest.approx(1.025 * 70 ** 3)
    assert f.to_model(f.to_full(3.7, "N"), "N") == pytest.approx(3.7)


def test_study_numbers():
    """The study's heave: 4 m / 13 s full scale is 0.057 m / 1.55 s at 1:70."""
    f = Froude(70.0)
    assert f.to_model(4.0, "m") == pytest.approx(0.0571, abs=1e-4)
    assert f.to_model(13.0, "s") == pytest.approx(1.554, abs=1e-3)
    assert f.full_step_ns(1_000_000) == round(1e6 * math.sqrt(70))


@pytest.mark.parametrize("kw", [dict(scale=0), dict(scale=-1), dict(scale=math.nan),
                                dict(scale=70, rho_ratio=0), dict(scale="70"),
                                dict(scale=1e300), dict(scale=70, rho_ratio=1e-300)])
def test_bad_scale(kw):     # 1e300: was an OverflowError (lambda^3) at the first step
    with pytest.raises(ValueError, match=r"must be a number in \[1e-06, 1e\+06\]"):
        Froude(**kw)


@pytest.mark.parametrize("unit", ["A", "V", "K", "furlong"])
def test_unscalable_units(unit):
    with pytest.raises(ValueError, match=unit):
        Froude(LAM).factor(unit)
