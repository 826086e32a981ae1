"""scenarios/barge3dof_moordyn_winches.yaml: the barge on MoorDyn lines through four
force-controlled motor-winches, against the same loop with ideal winches (each line's
tension = its allocated reference: the oracle of what the winches should deliver)."""

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.observers import read_recording
from cosim.scenario import run_scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "barge3dof_moordyn_winches.yaml"
RIG = ("winch", "line", "ring", "lead", "ff", "ctrl")
STOP, SETTLE = 10.0, 2.0


def _base():
    sc = yaml.safe_load(SCENARIO.read_text())
    sc["components"]["mooring"]["parameters"]["file"] = str(
        ROOT / "scenarios" / "mooring" / "barge_4lines.txt")
    sc.update(stop=STOP, expect=[])
    sc.pop("plot")
    return sc


def _ideal(sc):
    """The same loop with the rig components removed and alloc.T<i> -> barge.T<i>."""
    sc = copy.deepcopy(sc)
    rig = {f"{k}{i}" for k in RIG for i in range(1, 5)}

    def ends(c):
        return {side.strip().split(".")[0] for side in c.split("->")}

    for n in rig:
        del sc["components"][n]
    sc["order"] = [n for n in sc["order"] if n not in rig]
    sc["connections"] = [c for c in sc["connections"] if not ends(c) & rig]
    sc["connections"] += [f"alloc.T{i} -> barge.T{i}" for i in range(1, 5)]
    sc["record"]["variables"] = [v for v in sc["record"]["variables"]
                                 if v.split(".")[0] not in rig]
    sc.pop("safety")
    return sc


def _run(sc, tmp_path, name):
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(sc, sort_keys=False))
    s = run_scenario(path, tmp_path / name, plot=False)
    assert s["status"] == "completed", s["error"]
    d = read_recording(tmp_path / name)
    return d[d.time >= SETTLE]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("barge_winches")
    base = _base()
    return _run(base, tmp, "winches"), _run(_ideal(base), tmp, "ideal")


def test_barge_motion_matches_the_ideal_winch_loop(runs):
    """Surge, heave and pitch within 3 % of each motion's range of the ideal-winch run
    at every sample (measured over 2-10 s: 0.68 %, 0.10 %, 0.26 %)."""
    winches, ideal = runs
    for dof in ("barge.x", "barge.z", "barge.theta"):
        span = ideal[dof].max() - ideal[dof].min()
        err = np.abs(winches[dof].to_numpy() - ideal[dof].to_numpy()).max()
        assert err < 0.03 * span, (dof, err, span)
    # a real motion: 0.5 m heave and 2 deg pitch full scale, and a slow surge
    assert ideal["barge.z"].max() - ideal["barge.z"].min() > 0.01
    assert ideal["barge.theta"].max() - ideal["barge.theta"].min() > 0.05


def test_each_winch_tracks_its_reference(runs):
    """True line tension vs the allocated reference: RMS < 0.1 N and max < 0.2 N on
    references swinging 1.7-5.1 N (measured 0.014-0.044 N RMS, <= 0.081 N max)."""
    winches, _ = runs
    for i in range(1, 5):
        ref = winches[f"alloc.T{i}"].to_numpy()
        err = winches[f"line{i}.T"].to_numpy() - ref
        assert np.sqrt(np.mean(err ** 2)) < 0.1, i
        assert np.abs(err).max() < 0.2, i
        assert ref.max() - ref.min() > 1.0, i
        assert winches[f"line{i}.T"].min() > 1.0, i      # taut all along


def test_lines_carry_the_mooring_resultant(runs):
    """The four measured tensions reproduce the MoorDyn resultant on the barge: the
    line part of the barge's applied force (total minus waves) vs mooring [fx, fz, my]
    within 3 % RMS of each component's range (measured 1.0 %, 1.4 %, 1.0 %: the
    tracking error, and the tensions act one step after the reference)."""
    winches, _ = runs
    for total, wave, moor in (("barge.F_X", "wx.y", "mooring.fx"),
                              ("barge.F_Z", "wz.y", "mooring.fz"),
                              ("barge.F_M", "wm.y", "mooring.my")):
        lines = winches[total].to_numpy() - winches[wave].to_numpy()
        want = winches[moor].to_numpy()
        span = want.max() - want.min()
        assert np.sqrt(np.mean((lines - want) ** 2)) < 0.03 * span, (moor, span)
