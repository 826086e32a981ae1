"""Body mode of the mooring components (dofs 3 and 6): fairleads moved rigidly with a
body, the resultant force and moment about the body reference point, against MoorPy's
own Body (statics), against MoorDyn's own point forces (r x F) and against the
full-scale run (Froude)."""

import contextlib
import io
import math
import re

import moorpy
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cosim import registry
from cosim.component import ComponentError
from cosim.scaling import Froude

from mooring_helpers import ROOT

BARGE = ROOT / "scenarios" / "mooring" / "barge_4lines.txt"
SPREAD = ROOT / "scenarios" / "mooring" / "fpso_spread8.txt"
FORCES = ("fx", "fy", "fz", "mx", "my", "mz")
POSE6 = ("surge", "sway", "heave", "roll", "pitch", "yaw")


def make(typ, file, **params):
    c = registry.create(typ, "m", {"file": str(file), **params})
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    return c


def moorpy_body(file, r6, ref=(0.0, 0.0, 0.0)):
    """MoorPy's statics of the file's lines with every coupled point attached to one
    fixed Body at r6 (full scale; points relative to ``ref`` at rest): (f6 about the
    body reference point, tension per fairlead)."""
    with contextlib.redirect_stdout(io.StringIO()):
        ms = moorpy.System(file=str(file))
        body = ms.addBody(-1, np.zeros(6))
        fair = [p for p in ms.pointList if p.type == -1]      # MoorPy: coupled = -1
        for p in fair:
            p.type = 1
            body.attachPoint(p.number, np.array(p.r) - ref)
        ms.initialize()
        body.setPosition(np.concatenate([np.add(ref, r6[:3]), r6[3:]]))
        for line in ms.lineList:
            line.staticSolve()
    return (body.getForces(lines_only=True),
            [np.linalg.norm(p.getForces(lines_only=True)) for p in fair])


def test_statics_3dof_moordyn_vs_moorpy_body():
    """Surged 21 m, heaved 1.4 m, pitched 1.7 deg (1:70: 0.3 m, 0.02 m, 0.03 rad):
    MoorDyn's relaxed lines give MoorPy's body force, pitch moment and line tensions
    within 1 % (measured: 0.1 %)."""
    f = Froude(70.0, 1.025)
    c = make("moordyn_mooring", BARGE, scale=70.0, rho_ratio=1.025, dofs=3,
             surge=0.3, heave=0.02, pitch=0.03)
    f6, tens = moorpy_body(BARGE, [0.3 * 70, 0.0, 0.02 * 70, 0.0, 0.03, 0.0])
    assert c.fx * f.force == pytest.approx(f6[0], rel=0.01)
    assert c.fz * f.force == pytest.approx(f6[2], rel=0.01)
    assert c.my * f.factor("N.m") == pytest.approx(f6[4], rel=0.01)
    for i, t in enumerate(tens, 1):
        assert getattr(c, f"T{i}") * f.force == pytest.approx(t, rel=0.01)
    assert abs(f6[0]) > 1e5 and abs(f6[4]) > 5e6     # a real offset, not the balance
    assert c.fy == c.mx == c.mz == 0.0               # lines in x-z planes: exactly 0
    c.free()


@pytest.mark.parametrize("typ, rel", [("catenary_mooring", 1e-7), ("moordyn_mooring", 0.01)])
def test_statics_6dof_vs_moorpy_body(typ, rel, tmp_path):
    """8-line spread at a pose with all six DOFs: MoorPy's catenary through our
    kinematics equals MoorPy's Body (1e-7, the catenary solver's tolerance; the rotation
    convention is MoorPy's); MoorDyn is within 1 % of the largest force / moment
    component (40 segments)."""
    file = tmp_path / "spread40.txt"
    file.write_text(re.sub(r"4000\.0    20 ", "4000.0    40 ", SPREAD.read_text()))
    ref = (1.0, -2.0, -5.0)
    pose = dict(zip(POSE6, (0.2, -0.15, 0.01, 0.02, -0.03, 0.05)))
    c = make(typ, file, scale=70.0, rho_ratio=1.0, dofs=6, ref_x=ref[0], ref_y=ref[1],
             ref_z=ref[2], **pose)
    f = Froude(70.0, 1.0)
    r6 = [pose[k] * (70.0 if i < 3 else 1.0) for i, k in enumerate(POSE6)]
    f6, tens = moorpy_body(file, np.array(r6), np.array(ref))
    got = [getattr(c, k) * (f.force if i < 3 else f.factor("N.m"))
           for i, k in enumerate(FORCES)]
    scale_f, scale_m = max(abs(f6[:3])), max(abs(f6[3:]))
    for i in range(6):
        assert got[i] == pytest.approx(f6[i], abs=rel * (scale_f if i < 3 else scale_m))
    for i, t in enumerate(tens, 1):
        assert getattr(c, f"T{i}") * f.force == pytest.approx(t, rel=rel)
    c.free()


def test_moment_is_the_sum_of_r_cross_f_of_moordyn_point_forces():
    """1:70, 6-DOF motion: at every step mx, my, mz equal sum (p_i - o) x F_i of the
    fairlead positions and forces MoorDyn reports itself, scaled by rho 70^4, and the
    positions are o + R a_i with scipy's intrinsic z-y'-x'' rotation."""
    import moordyn

    f = Froude(70.0, 1.025)
    ref = np.array([2.0, 1.0, -1.0])
    c = make("moordyn_mooring", SPREAD, scale=70.0, rho_ratio=1.025, dofs=6,
             ref_x=ref[0], ref_y=ref[1], ref_z=ref[2])
    arms = [np.array(p) - ref for p in c._lines.fairleads]
    pts = [moordyn.GetPoint(c._md, i) for i in c._lines.fairlead_ids]
    dt, worst = 0.01, 0.0
    for k in range(60):
        t = (k + 1) * dt
        amp = (0.05, 0.03, 0.02, 0.02, 0.03, 0.04)
        for i, key in enumerate(POSE6):
            setattr(c, key, amp[i] * math.sin(2 * math.pi * t / (0.8 + 0.1 * i)))
        c.do_step(k * dt, dt)
        o = ref + 70.0 * np.array([c.surge, c.sway, c.heave])
        rot = Rotation.from_euler("ZYX", [c.yaw, c.pitch, c.roll]).as_matrix()
        p = np.array([moordyn.GetPointPos(q) for q in pts])
        F = np.array([moordyn.GetPointForce(q) for q in pts])
        assert p == pytest.approx(np.array([o + rot @ a for a in arms]), abs=1e-9)
        m = np.cross(p - o, F).sum(axis=0) / f.factor("N.m")
        assert [c.mx, c.my, c.mz] == pytest.approx(m, rel=1e-9, abs=1e-9 * abs(m).max())
        assert [c.fx, c.fy, c.fz] == pytest.approx(F.sum(axis=0) / f.force, rel=1e-9,
                                                   abs=1e-9 * abs(F).max() / f.force)
        worst = max(worst, abs(m).max())
    assert worst > 0.5                              # N m at model scale: a real moment
    c.free()


def test_froude_interface_3dof_reproduces_the_full_scale_run():
    """dofs 3 at 1:70 equals the full-scale run (lengths and times scaled, pitch not)
    with forces scaled by rho 70^3 and the pitch moment by rho 70^4."""
    f = Froude(70.0, 1.025)
    model = make("moordyn_mooring", BARGE, scale=70.0, rho_ratio=1.025, dofs=3)
    full = make("moordyn_mooring", BARGE, scale=1.0, rho_ratio=1.0, dofs=3)
    dt, n, period = 0.01, 200, 0.837
    for k in range(n):
        t = (k + 1) * dt
        w = 2 * math.pi * t / period
        model.surge, model.heave, model.pitch = 0.02 * math.sin(w), 0.03 * math.cos(w), \
            0.02 * math.sin(w + 1)
        full.surge, full.heave, full.pitch = 70 * model.surge, 70 * model.heave, model.pitch
        model.do_step(k * dt, dt)
        full.do_step(k * dt * f.time, dt * f.time)
        for key in ("fx", "fz", "T1", "T2", "T3", "T4"):
            assert getattr(model, key) * f.force == pytest.approx(getattr(full, key), rel=1e-6)
        assert model.my * f.factor("N.m") == pytest.approx(full.my, rel=1e-6, abs=1.0)
    assert abs(full.my) > 1e5
    model.free()
    full.free()


def test_dofs3_and_6_at_zero_rotation_are_the_heave_mode():
    """The body modes at zero angles put the fairleads where the heave mode does (the
    same forces and tensions to 1e-12, the same moments in both body modes); the heave
    mode moves points, not a body: no moments."""
    keys = ("fx", "fy", "fz", "T1", "T3", "f_ref")
    outs = {dofs: make("catenary_mooring", BARGE, dofs=dofs, surge=0.05, heave=-0.01)
            for dofs in (1, 3, 6)}
    for dofs in (3, 6):
        assert [getattr(outs[dofs], k) for k in keys] == \
            pytest.approx([getattr(outs[1], k) for k in keys], rel=1e-12, abs=1e-12)
    assert [outs[3].mx, outs[3].my, outs[3].mz] == \
        pytest.approx([outs[6].mx, outs[6].my, outs[6].mz], rel=1e-12, abs=1e-12)
    assert abs(outs[3].my) > 0.01 and abs(outs[1].fx) > 0.01   # surged: pitch moment, fx
    assert outs[1].mx == outs[1].my == outs[1].mz == 0.0


def test_bad_dofs_and_rotation_outside_the_mode():
    with pytest.raises(ValueError, match="dofs must be 1, 3 or 6, got 2"):
        registry.create("catenary_mooring", "m", {"file": str(BARGE), "dofs": 2})
    c = make("catenary_mooring", BARGE, dofs=3)
    c.roll = 0.01
    with pytest.raises(ComponentError, match=r"input roll = 0.01 needs dofs: 6 \(dofs is 3\)"):
        c.do_step(0.0, 0.01)
    c = make("catenary_mooring", BARGE)
    c.pitch = 0.01
    with pytest.raises(ComponentError, match=r"input pitch = 0.01 needs dofs: 3"):
        c.do_step(0.0, 0.01)
