"""The shipped irregular heave is the generator's output and has the spectrum's Hs."""

import importlib.util
import math

import numpy as np

from mooring_helpers import ROOT

spec = importlib.util.spec_from_file_location(
    "make_irregular_heave", ROOT / "tools" / "data" / "make_irregular_heave.py")
gen = importlib.util.module_from_spec(spec)
spec.loader.exec_module(gen)


def test_shipped_record_is_reproducible(tmp_path):
    out = tmp_path / "h.csv"
    assert gen.main([str(out), "--seed", "7", "--duration", "30"]) == 0
    assert out.read_text() == (ROOT / "scenarios" / "mooring" /
                               "irregular_heave_1to70.csv").read_text()


def test_spectrum_integrates_to_hs():
    """4 sqrt(m0) of the discretised JONSWAP = Hs within 3 % (0.5-3 wp keeps > 97 %
    of the energy), and the record's own std agrees over a long window."""
    wp = 2 * math.pi / gen.TP
    w = np.linspace(0.5 * wp, 3 * wp, gen.N_COMP)
    m0 = (gen.jonswap(w) * (w[1] - w[0])).sum()
    assert abs(4 * math.sqrt(m0) / gen.HS - 1) < 0.03
    t = np.arange(20.0, 3600.0, 0.5)
    eta = gen.heave_full(t, 7)
    assert abs(4 * eta.std() / gen.HS - 1) < 0.06
