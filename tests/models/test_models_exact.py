"""The drive's exact (matrix-exponential) step against RK4, the fine-RK4 reference and the
monolithic oracle, with and without saturation (cosim/models/drive.py: drive_exact).

* expm / balance / _gamma agree with scipy.linalg.expm;
* the certification is sound: whenever drive_exact takes a step, a fine RK4 run of the
  clamped equations over that step never touches a limit, and lands on the same state;
* winch trajectories: unsaturated, the exact step is taken every step and is closer to the
  fine reference than RK4 at max_substep; saturated, the steps with a limit fall back to
  RK4 and the two integrators give the same saturation behaviour;
* the rig against the monolithic solve_ivp oracle with the identified set (where the
  exact step is taken every step).
"""

import math
import random
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.linalg import expm as scipy_expm

import cosim.models.drive as drive
from cosim import registry
from cosim.master import Execution, System
from cosim.models.monolithic import RigParameters, simulate
from cosim.observers import MemoryRecorder

from models_helpers import started

SETS = list(drive.PARAMETER_SETS)
WATCH = ["q", "xi", "theta", "w", "i", "u_a", "w0", "l_w", "v_w"]


def constants(ps, **over):
    p = {**drive.PARAMETER_SETS[ps], **drive.TARGET_DEFAULTS, **over}
    return drive.motor_constants(SimpleNamespace(**p)), p


@pytest.mark.parametrize("ps", SETS)
@pytest.mark.parametrize("kT", [0.0, 0.0465])
@pytest.mark.parametrize("tau", [4e-5, 1e-3, 1e-2])
def test_gamma_matches_scipy_expm(ps, kT, tau):
    c, p = constants(ps)
    A = drive.drive_matrix(c, p["J_m"], kT)
    P, G = drive._gamma(A, tau)
    M = np.zeros((10, 10))
    M[:5, :5] = np.array(A) * tau
    M[:5, 5:] = np.eye(5) * tau
    E = scipy_expm(M)
    for mine, ref in ((P, E[:5, :5]), (G, E[:5, 5:])):
        # column-wise relative: the states have very different units
        err = np.abs(np.array(mine) - ref) / np.abs(ref).max(axis=0)
        assert err.max() < 1e-11


def test_balance_is_an_exact_similarity():
    c, p = constants("datasheet")
    A = drive.drive_matrix(c, p["J_m"])
    Ab, d = drive.balance(A)
    assert all(math.frexp(x)[0] == 0.5 for x in d)          # powers of two
    for r in range(5):
        for col in range(5):
            assert Ab[r][col] * d[r] / d[col] == A[r][col]   # A = D Ab D^-1, no rounding


def _fine_clamped(c, x, u_in, dt, J, T0, kT, inj, n=2000):
    """Fine RK4 of the full (clamped) equations; also whether any limit was touched."""
    (_, Tp1, tz_tp1, Kp, w_max, rpm_s, kp, ki, u_sup, ri_max, R, KE, *_rest) = c
    touched = False
    h = dt / n
    for _ in range(n):
        q, xi, th, w, i = x
        for s in (0.0, 0.5 * h, h):                         # probe along the substep
            qs = q + s * (u_in - q) / Tp1
            w0 = Kp * (qs + tz_tp1 * (u_in - qs))
            ua = kp * (w0 * rpm_s - w) + ki * xi
            if abs(w0) > w_max or abs(ua) > u_sup or abs(ua - KE * w) > ri_max:
                touched = True
        x = drive.drive_rk4(c, *x, u_in, 1, h, J, T0, kT, inj)
    return x, touched


@pytest.mark.parametrize("ps", SETS)
def test_certified_steps_never_touch_a_limit(ps):
    """Random states near the operating region, random held inputs: drive_exact only
    takes the step when the clamped dynamics stay off every limit over it."""
    c, p = constants(ps)
    rng = random.Random(7)
    dt = 1e-3
    n = drive.substeps_for(dt, p["max_substep"])
    taken = refused_touching = 0
    for trial in range(120):
        observer = trial % 2 == 1
        kT = 0.0465 if observer else 0.0
        J = p["J_m"] * (1.3 if observer else 1.0)
        tab = drive.exact_tables(c, J, kT, dt, n)
        u_in = rng.uniform(-10.0, 10.0)
        q = u_in + rng.gauss(0.0, 0.02)                  # filter near the command
        w_target = drive.target_speed(c, q, u_in) * c[5]
        w = w_target + rng.gauss(0.0, 1.2 / p["drive_kp"])     # ~1 V of PI error
        T0 = rng.uniform(0.0, 15.0)
        i = c[15] * T0 / p["K_T"] + rng.gauss(0.0, 0.1)
        xi = (p["R_a"] * i + c[11] * w) / p["drive_ki"] + rng.gauss(0.0, 0.002)
        th = rng.uniform(-100.0, 100.0) if not observer else rng.uniform(-1.0, 1.0)
        inj = (0.0, rng.gauss(0.0, 0.1), 0.0, 0.0) if observer else None
        x0 = (q, xi, th, w, i)
        args = (c, tab) + x0 + (u_in, J, T0, kT) + (inj or (0.0,) * 4)
        got = drive.drive_exact(*args)
        ref, touched = _fine_clamped(c, x0, u_in, dt, J, T0, kT, inj)
        if got is None:
            refused_touching += touched
            continue
        taken += 1
        assert not touched, (trial, x0)
        scale = [1.0, 1e-3, 1.0, 1.0, 0.1]               # V, rad, rad, rad/s, A
        assert max(abs(a - b) / s for a, b, s in zip(got, ref, scale)) < 1e-6, trial
    assert taken >= 20 and refused_touching >= 5         # both branches exercised


def _winch_run(params, inputs, steps=1500, dt=1e-3):
    comp = started("motor_winch", inputs=inputs(0.0), **params)
    rows = []
    for k in range(steps):
        comp.set(inputs(k * dt))
        comp.do_step(k * dt, dt)
        rows.append(comp.get(WATCH))
    return np.array(rows)


class _Count:
    def __init__(self, monkeypatch):
        self.taken = self.refused = 0
        orig = drive.drive_exact

        def counted(*args):
            x = orig(*args)
            if x is None:
                self.refused += 1
            else:
                self.taken += 1
            return x
        monkeypatch.setattr(drive, "drive_exact", counted)
        import cosim.models.observer as observer
        import cosim.models.winch as winch
        monkeypatch.setattr(winch, "drive_exact", counted)
        monkeypatch.setattr(observer, "drive_exact", counted)


def smooth_inputs(t):
    # small and smooth enough that even the datasheet drive stays off its limits
    return {"u": 0.3 * math.sin(2.0 * t) + 0.1, "T": 6.0 + 2.0 * math.sin(3.0 * t)}


def saturating_inputs(t):
    # tests/fmi twin input: big command, a pulse beyond +-u_max, current limit
    return {"u": 4.0 * math.sin(6.0 * t) + (12.0 if 0.8 < t < 0.9 else 0.0),
            "T": max(0.0, 6.0 + 8.0 * math.sin(11.0 * t))}


FINE = {"datasheet": 1e-6, "identified": 1e-5}


@pytest.mark.parametrize("ps", SETS)
def test_unsaturated_winch_is_exact_and_closer_to_the_reference(ps, monkeypatch):
    count = _Count(monkeypatch)
    exact = _winch_run({"parameter_set": ps}, smooth_inputs)
    # the first steps are limited for real: the winch starts at standstill with u != 0
    assert count.refused <= 3 and count.taken + count.refused == 1500
    rk4 = _winch_run({"parameter_set": ps, "integrator": "rk4"}, smooth_inputs)
    fine = _winch_run({"parameter_set": ps, "integrator": "rk4", "max_substep": FINE[ps]},
                      smooth_inputs)
    # after the start-up steps (RK4 on both, as coarse as before)
    exact, rk4, fine = exact[10:], rk4[10:], fine[10:]
    scale = np.abs(fine).max(axis=0) + 1e-12
    err_exact = np.abs(exact - fine).max(axis=0) / scale
    err_rk4 = np.abs(rk4 - fine).max(axis=0) / scale
    # the fine reference itself carries RK4 error ~ (FINE / max_substep)^4 of the coarse one
    assert err_exact.max() < 1e-6, dict(zip(WATCH, err_exact))
    assert err_exact.max() <= err_rk4.max(), (dict(zip(WATCH, err_exact)),
                                             dict(zip(WATCH, err_rk4)))
    assert np.abs(exact - rk4).max(axis=0)[WATCH.index("l_w")] < 1e-6   # m


@pytest.mark.parametrize("ps", SETS)
def test_saturated_winch_falls_back_and_saturates_like_rk4(ps, monkeypatch):
    count = _Count(monkeypatch)
    exact = _winch_run({"parameter_set": ps}, saturating_inputs)
    assert count.refused > 0 and count.taken > 0 or ps == "datasheet" and count.refused > 0
    rk4 = _winch_run({"parameter_set": ps, "integrator": "rk4"}, saturating_inputs)
    fine = _winch_run({"parameter_set": ps, "integrator": "rk4", "max_substep": FINE[ps]},
                      saturating_inputs)
    scale = np.abs(fine).max(axis=0) + 1e-12
    err_exact = np.abs(exact - fine).max(axis=0) / scale
    err_rk4 = np.abs(rk4 - fine).max(axis=0) / scale
    # limited steps are RK4 steps, so the exact integrator is no worse than RK4 anywhere
    assert np.all(err_exact <= 1.05 * err_rk4 + 1e-9), (dict(zip(WATCH, err_exact)),
                                                        dict(zip(WATCH, err_rk4)))
    # saturation behaviour: the same speed plateau in the 12 V pulse (u_in clamped to 10 V)
    # and the same current limit
    k = slice(850, 900)
    w0 = WATCH.index("w0")
    assert np.allclose(exact[k, w0], rk4[k, w0], rtol=1e-6)
    i_max = drive.PARAMETER_SETS[ps]["i_max"]
    assert np.abs(exact[:, WATCH.index("i")]).max() <= i_max * 1.001


def test_integrator_parameter_is_checked():
    with pytest.raises(Exception, match="integrator must be one of exact, rk4"):
        started("motor_winch", integrator="euler")


# -- the rig against the monolithic oracle, identified set (exact step every step) -----

IDENT = drive.PARAMETER_SETS["identified"]


def _rig(h, integrator, l0, stop=1.0):
    s = System()
    s.add("wave", registry.create("wave_sine", "wave", {"amplitude": 0.057, "period": 1.55}))
    s.add("u", registry.create("sine", "u", {"amplitude": 2.0, "period": 0.8}))
    s.add("winch", registry.create("motor_winch", "winch", {
        "l_start": l0, "parameter_set": "identified", "integrator": integrator}))
    s.add("vessel", registry.create("heave_vessel", "vessel", {"m": 0.0, "x0": 0.8}))
    for a, b in [("wave.z", "vessel.z_osc"), ("winch.l_w", "vessel.l_w"),
                 ("winch.v_w", "vessel.v_w"), ("vessel.T", "winch.T"), ("u.y", "winch.u")]:
        s.connect(a, b)
    ex = Execution(s, algorithm="gauss-seidel", base_step=h, stop=stop)
    rec = MemoryRecorder(["vessel.T", "winch.l_w"])
    ex.add_observer(rec)
    assert ex.run().status == "completed"
    return rec.frame()


def test_identified_rig_matches_monolithic_oracle_with_both_integrators(monkeypatch):
    l0 = 5.0 / 50.0
    t = np.arange(0.0, 1.0 + 1e-9, 0.004)
    p = RigParameters(R=IDENT["R_a"], KE=IDENT["K_E"], Kf=IDENT["K_f"], L=IDENT["L_a"],
                      KT=IDENT["K_T"], J=IDENT["J_m"], eta=IDENT["gear_efficiency"],
                      n_s=IDENT["shaft_ratio"], kp=IDENT["drive_kp"], ki=IDENT["drive_ki"],
                      i_max=IDENT["i_max"])
    oracle = simulate(p, lambda s: 2.0 * math.sin(2 * math.pi * s / 0.8),
                      lambda s: 0.5 + 0.057 * math.sin(2 * math.pi * s / 1.55), t, l0,
                      rtol=1e-7, atol=1e-9)
    assert np.ptp(oracle["T"]) > 1.0
    count = _Count(monkeypatch)
    err = {}
    for integ in ("exact", "rk4"):
        df = _rig(1e-3, integ, l0)
        T = df["vessel.T"].to_numpy()[::4]
        err[integ] = float(np.max(np.abs(T - oracle["T"])))
        if integ == "exact":
            assert count.refused == 0 and count.taken == 1000
            T_exact = df["vessel.T"].to_numpy()
        else:
            assert np.max(np.abs(df["vessel.T"].to_numpy() - T_exact)) < 1e-3   # N
    assert err["exact"] < 0.02 and err["rk4"] < 0.02


# -- the C twin on the exact path ------------------------------------------------------

@pytest.fixture(scope="module")
def winch_fmu(tmp_path_factory):
    import shutil
    if shutil.which("gcc") is None:
        pytest.skip("gcc needed to build the FMU")
    from cosim.fmi.build import build_fmu, model_dirs
    d = next(p for p in model_dirs() if p.name == "motor_winch")
    return build_fmu(d, tmp_path_factory.mktemp("winch_fmu"))


@pytest.mark.parametrize("ps", SETS)
@pytest.mark.parametrize("inputs", [smooth_inputs, saturating_inputs], ids=["smooth", "saturating"])
def test_c_twin_takes_the_same_exact_steps_bit_for_bit(winch_fmu, ps, inputs, monkeypatch):
    from cosim.fmi import FmuComponent
    count = _Count(monkeypatch)
    native = started("motor_winch", inputs=inputs(0.0), parameter_set=ps)
    fmu = FmuComponent(winch_fmu, "fmu", {"parameter_set": ps})
    fmu.setup_experiment(0.0)
    fmu.enter_initialization_mode()
    fmu.set(inputs(0.0))
    fmu.exit_initialization_mode()
    worst = 0.0
    for k in range(1000):
        for comp in (native, fmu):
            comp.set(inputs(k * 1e-3))
            comp.do_step(k * 1e-3, 1e-3)
        a, b = np.array(native.get(WATCH)), np.array(fmu.get(WATCH))
        worst = max(worst, float(np.max(np.abs(a - b))))
    fmu.free()
    assert worst <= 1e-9                       # in practice 0: the same operations
    assert count.taken > (990 if inputs is smooth_inputs else 0)
