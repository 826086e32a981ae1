"""tools/peer/libcosim_systems.py on systems the test writes: it finds the system
files, runs both tools, compares, and reports what each refused."""

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from test_osp_functions import FUNCTION_CONNECTIONS, FUNCTIONS, LAG, _sim, _system

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools" / "peer"))
import libcosim_systems as peer  # noqa: E402

pytestmark = pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")


def test_compare_interpolates_off_grid_times_and_treats_shared_nan_as_agreement():
    a = {"time_ns": [0, 10, 20], "values": {"s.x": [0.0, 1.0, 2.0], "s.n": [np.nan] * 3,
                                           "s.only_cosim": [0.0] * 3}}
    b = {"time_ns": [5, 15], "values": {"s.x": [0.5, 1.6], "s.n": [np.nan, np.nan]}}
    r = peer.compare(a, b)
    assert r["interpolated"] and r["times"] == 2 and r["variables"] == 2
    assert r["max_abs"] == pytest.approx(0.1) and r["worst"] == "s.x"
    assert r["max_rel"] == pytest.approx(0.1 / 1.6) and r["nan_both"] == 2
    b["values"]["s.n"] = [np.nan, 1.0]
    assert np.isnan(peer.compare(a, b)["max_abs"])


def test_the_tool_runs_a_folder_of_systems_in_both(tmp_path):
    data = tmp_path / "data"
    sims = (_sim("a", u=1.0, T=0.1) + _sim("b", u=2.0, T=0.2) + _sim("c", T=0.05)
            + _sim("d", T=0.05) + _sim("e", T=0.05))
    _system(data / "functions", sims, FUNCTION_CONNECTIONS, FUNCTIONS)
    ssd = data / "two_lags"
    shutil.copytree(Path(__file__).parent / "data", ssd)
    shutil.copy(LAG, ssd / "lag.fmu")
    bad = _system(data / "bad", _sim("a"), "", end="")
    bad.write_text(bad.read_text().replace("fixedStep", "bogus"))
    (data / "notes.xml").write_text("<notes/>")            # not a system file: skipped
    report = peer.run_all(data, 0.2, 1e-3)
    got = {s["file"]: s for s in report["systems"]}
    assert sorted(got) == ["bad/OspSystemStructure.xml", "functions/OspSystemStructure.xml",
                           "two_lags/SystemStructure.ssd"]
    for name, stop, n in (("functions/OspSystemStructure.xml", 0.5, 5),
                          ("two_lags/SystemStructure.ssd", 1.0, 2)):
        s = got[name]
        assert s["cosim"] == s["libcosim"] == "ran" and s["stop"] == stop
        assert s["variables"] == n and s["times"] == round(stop / 1e-3)
        assert s["max_rel"] < 1e-12, s
    s = got["bad/OspSystemStructure.xml"]
    assert s["cosim"].startswith("refused: ") and "algorithm 'bogus'" in s["cosim"]
    assert s["libcosim"].startswith("refused: ") and "max_abs" not in s
