"""The drive kernel's exact piecewise-linear step (cosim/models/kernels/drive.c) against
independent references.

* each mode's matrix is the Jacobian of the kernel's right-hand side, and that
  right-hand side is the clamped model of cosim/models/drive.py (written again here in
  numpy-free Python from the docstring's equations);
* Gamma(tau) agrees with scipy.linalg.expm;
* the exact step against a fine reference - scipy's DOP853 at rtol 1e-12 on the same
  piecewise model with the same held inputs - with saturating commands (supply and
  current limit, anti-windup, the +-10 V input clamp): the stated accuracy, for the
  winch and for the observer's form (tension slope kT and output injection);
* the rig against the monolithic oracle, the kernel state in get_state/set_state, the
  native and FMU forms bit for bit, and the missing-compiler error.
"""

import math
import random
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm as scipy_expm

from cosim import registry
from cosim.errors import UserError
from cosim.master import Execution, System
from cosim.models import kernels
from cosim.models.drive import PARAMETER_SETS, RPM, TARGET_DEFAULTS, motor_params
from cosim.models.monolithic import RigParameters, simulate
from cosim.observers import MemoryRecorder

from models_helpers import started

SETS = list(PARAMETER_SETS)
WATCH = ["q", "xi", "theta", "w", "i", "u_a", "w0", "l_w", "v_w"]
STATES = ["q", "xi", "theta", "w", "i"]


def params(ps, **over):
    return SimpleNamespace(**{**PARAMETER_SETS[ps], **TARGET_DEFAULTS, **over})


def reference_rhs(p, J, kT, inj=(0.0, 0.0, 0.0, 0.0)):
    """The clamped drive of cosim/models/drive.py's docstring, held inputs u_in, T0."""
    n_s, N = p.shaft_ratio, p.gear_ratio
    alpha = p.r * n_s / (N * p.gear_efficiency)

    def f(t, y, u_in, T0):
        q, xi, th, w, i = y
        w0 = p.Kp_target * (q + p.Tz / p.Tp1 * (u_in - q))
        w0 = min(max(w0, -p.w_max), p.w_max)
        e = w0 * RPM / n_s - w
        ua_pi = p.drive_kp * e + p.drive_ki * xi
        ua = min(max(ua_pi, -p.u_supply), p.u_supply)
        ua = min(max(ua, p.K_E * w - p.R_a * p.i_max), p.K_E * w + p.R_a * p.i_max)
        dxi = 0.0 if (ua != ua_pi and e * (ua_pi - ua) > 0) else e
        return [(u_in - q) / p.Tp1, dxi + inj[0], w + inj[1],
                (-p.K_f * w + p.K_T * i - alpha * (T0 + kT * th)) / J + inj[2],
                (ua - p.R_a * i - p.K_E * w) / p.L_a + inj[3]]
    return f


def drive(ps, J=None, kT=0.0, exact=True, **over):
    ffi, lib = kernels.load()
    p = params(ps, **over)
    d = ffi.new("cosim_drive *")
    lib.cosim_drive_setup(d, motor_params(p), p.J_m if J is None else J, kT, exact)
    return d, p


def random_state(p, rng):
    u_in = rng.uniform(-10.0, 10.0)
    q = u_in + rng.gauss(0.0, 0.05)
    if rng.random() < 0.2:                     # target speed beyond +-w_max
        q = rng.choice((-1.0, 1.0)) * rng.uniform(10.2, 11.0)
    w = p.Kp_target * q * RPM / p.shaft_ratio + rng.gauss(0.0, 30.0 / p.drive_kp)
    return u_in, [q, rng.gauss(0.0, 0.5), rng.uniform(-50.0, 50.0), w, rng.gauss(0.0, 1.5)]


@pytest.mark.parametrize("ps", SETS)
def test_kernel_rhs_is_the_clamped_model_and_modes_are_affine(ps):
    ffi, lib = kernels.load()
    rng = random.Random(3)
    kT, J = 0.05, PARAMETER_SETS[ps]["J_m"] * 1.4
    d, p = drive(ps, J=J, kT=kT)
    inj = [0.01, -0.2, 3.0, 0.5]
    ref = reference_rhs(p, J, kT, inj)
    seen = set()
    A = ffi.new("double[25]")
    dx, dx2 = ffi.new("double[5]"), ffi.new("double[5]")
    for _ in range(400):
        u_in, x = random_state(p, rng)
        T0 = rng.uniform(0.0, 10.0)
        lib.cosim_drive_rhs(d, x, u_in, T0, inj, dx)
        want = ref(0.0, x, u_in, T0)
        scale = [1e3, 1e3, 1e3, 1e6, 1e5]
        assert all(abs(a - b) <= 1e-12 * s for a, b, s in zip(dx, want, scale)), (x, list(dx))
        mode = lib.cosim_drive_mode(d, x, u_in)
        seen.add(mode)
        # within the mode the right-hand side is affine with the mode's matrix
        lib.cosim_drive_matrix(d, mode, A)
        step = [1e-7, 1e-7, 1e-5, 1e-5, 1e-7]
        for col in range(5):
            y = list(x)
            y[col] += step[col]
            if lib.cosim_drive_mode(d, y, u_in) != mode:
                continue
            lib.cosim_drive_rhs(d, y, u_in, T0, inj, dx2)
            for r in range(5):
                fd = (dx2[r] - dx[r]) / step[col]
                rounding = 1e-13 * scale[r] / step[col]      # cancellation in the sums
                assert abs(fd - A[5 * r + col]) <= 1e-6 * abs(A[5 * r + col]) + rounding, \
                    (mode, r, col, fd, A[5 * r + col])
    # free, supply (and for the datasheet current) limits, frozen integrator, w_max
    assert len(seen) >= 4, seen


@pytest.mark.parametrize("ps", SETS)
@pytest.mark.parametrize("mode", [0, 3, 8, 11, 14])
@pytest.mark.parametrize("tau", [1e-5, 1e-3])
def test_gamma_matches_scipy_expm(ps, mode, tau):
    ffi, lib = kernels.load()
    d, _ = drive(ps, kT=0.0465)
    A, G = ffi.new("double[25]"), ffi.new("double[25]")
    lib.cosim_drive_matrix(d, mode, A)
    lib.cosim_drive_gamma(d, mode, tau, G)
    M = np.zeros((10, 10))
    M[:5, :5] = np.array(list(A)).reshape(5, 5) * tau
    M[:5, 5:] = np.eye(5) * tau
    ref = scipy_expm(M)[:5, 5:]
    err = np.abs(np.array(list(G)).reshape(5, 5) - ref) / np.abs(ref).max(axis=0)
    assert err.max() < 1e-11


def saturating_inputs(t):
    # a command beyond +-u_max, current and supply limits, a jittering command (every
    # step puts the datasheet drive into its current limit, as the controller does)
    return {"u": 4.0 * math.sin(6.0 * t) + (12.0 if 0.08 < t < 0.09 else 0.0)
            + 0.02 * math.sin(917.0 * t),
            "T": max(0.0, 6.0 + 8.0 * math.sin(11.0 * t))}


def _reference_run(p, J, kT, x0, inputs, steps, dt, inj=None):
    """DOP853 at rtol 1e-12 over each held-input step of the clamped model."""
    y = np.array(x0, float)
    out = []
    for k in range(steps):
        inp = inputs(k * dt)
        g = inj(k) if inj else (0.0,) * 4
        f = reference_rhs(p, J, kT, g)
        u_in = min(max(inp["u"], -p.u_max), p.u_max)
        sol = solve_ivp(f, (0.0, dt), y, method="DOP853", rtol=1e-12,
                        atol=[1e-13, 1e-13, 1e-11, 1e-10, 1e-12], args=(u_in, inp["T"]))
        y = sol.y[:, -1]
        out.append(y)
    return np.array(out)


#: stated accuracy of the exact step, relative to each state's range, against the fine
#: reference (measured: winch datasheet 6e-9 in the integrator, 5e-9 in the current,
#: identified 2e-9; with spring and injection 8e-9 in the datasheet's current); RK4 at
#: max_substep for comparison: 5e-3 and 0.15 in the datasheet's integrator and current
EXACT_TOL = 3e-7


@pytest.mark.parametrize("ps", SETS)
def test_exact_winch_matches_the_fine_reference_through_the_limits(ps):
    steps, dt = 100, 1e-3
    runs = {}
    for integ in ("exact", "rk4"):
        c = started("motor_winch", inputs=saturating_inputs(0.0), parameter_set=ps,
                    integrator=integ)
        x0 = c.get(STATES)
        rows = []
        for k in range(steps):
            c.set(saturating_inputs(k * dt))
            c.do_step(k * dt, dt)
            rows.append(c.get(STATES))
        runs[integ] = np.array(rows)
        if integ == "exact":
            d = c._k.ptr.d
            events, fallback = d.n_events, d.n_fallback
    p = params(ps)
    ref = _reference_run(p, p.J_m, 0.0, x0, saturating_inputs, steps, dt)
    scale = np.abs(ref).max(axis=0)
    err = {k: np.abs(v - ref).max(axis=0) / scale for k, v in runs.items()}
    assert err["exact"].max() < EXACT_TOL, dict(zip(STATES, err["exact"]))
    assert err["exact"].max() < 0.01 * err["rk4"].max(), (err["exact"], err["rk4"])
    # the limits were really crossed, and located, with no chattering fallback
    assert events > (300 if ps == "datasheet" else 5) and fallback == 0
    i_max = PARAMETER_SETS[ps]["i_max"]
    if ps == "datasheet":
        assert np.abs(ref[:, 4]).max() > 0.9 * i_max


@pytest.mark.parametrize("ps", SETS)
def test_exact_drive_with_spring_and_injection_matches_the_fine_reference(ps):
    """The observer's form: tension T0 + kT theta and a held injection per step."""
    ffi, lib = kernels.load()
    kT = 50.0 * 0.04 * PARAMETER_SETS[ps]["shaft_ratio"] / 43.0
    J = PARAMETER_SETS[ps]["J_m"] * 1.2
    d, p = drive(ps, J=J, kT=kT)
    rng = random.Random(11)
    inj_seq = [(0.0, rng.gauss(0.0, 0.02), 0.0, 0.0) for _ in range(60)]
    x0 = [0.0, p.R_a * 1.0 / p.drive_ki, 0.1 / (0.04 * p.shaft_ratio / 43.0), 0.0, 1.0]
    d.x = x0
    rows = []
    for k in range(60):
        inp = saturating_inputs(k * 1e-3)
        u_in = lib.cosim_drive_clamp_input(d, inp["u"])
        lib.cosim_drive_step(d, u_in, inp["T"] - 10.0, list(inj_seq[k]), 1e-3)
        rows.append(list(d.x))
    ref = _reference_run(p, J, kT, x0, lambda t: {**saturating_inputs(t),
                                                  "T": saturating_inputs(t)["T"] - 10.0},
                         60, 1e-3, inj=lambda k: inj_seq[k])
    err = np.abs(np.array(rows) - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert err.max() < EXACT_TOL, err
    assert d.n_events > 0 or ps == "identified"


def _limit_cycle_counts(**over):
    """(switches, switches meeting Filippov's sliding condition, RK4-fallback steps) of
    100 steps of 1 ms of the datasheet winch at a held 5 V command and 5 N."""
    ffi, lib = kernels.load()
    p = params("datasheet", **over)
    k = ffi.new("cosim_winch *")
    lib.cosim_winch_setup(k, motor_params(p), 1)
    lib.cosim_winch_init(k, 0.0, 5.0, 0.0)
    lib.cosim_drive_prepare(ffi.addressof(k[0], "d"), 1e-3)
    for _ in range(100):
        lib.cosim_winch_step(k, 5.0, 5.0, 1e-3)
    return k.d.n_events, k.d.n_sliding, k.d.n_fallback


def test_sliding_condition_is_counted_only_where_both_fields_point_into_the_surface():
    """On the current-limit surface the limited (integrator frozen) and PI fields differ
    only in dxi/dt = e, so Filippov's condition sg r.F_L < 0 < sg r.F_PI needs
    |r.F_L| < ki |e|: with the datasheet's ki = 10 V/rad the crossings are transversal
    (a relay limit cycle, no sliding motion), with ki = 1e6 V/rad the drive chatters on
    the surface (the walk gives up to its RK4 fallback)."""
    events, sliding, fallback = _limit_cycle_counts()
    assert events > 5 and sliding == 0 and fallback == 0
    events, sliding, fallback = _limit_cycle_counts(drive_ki=1e6)
    assert sliding > 0.5 * events and fallback > 0


def test_integrator_parameter_is_checked():
    with pytest.raises(Exception, match="integrator must be one of exact, rk4"):
        started("motor_winch", integrator="euler")


def test_kernel_state_is_part_of_the_component_snapshot():
    c = started("motor_winch", inputs=saturating_inputs(0.0))
    for k in range(20):
        c.set(saturating_inputs(k * 1e-3))
        c.do_step(k * 1e-3, 1e-3)
    snap = c.get_state()
    trail = []
    for rep in range(2):
        c.set_state(snap)
        rows = []
        for k in range(20, 40):
            c.set(saturating_inputs(k * 1e-3))
            c.do_step(k * 1e-3, 1e-3)
            rows.append(c.get(WATCH))
        trail.append(rows)
    assert trail[0] == trail[1]
    assert trail[0][0] != trail[0][-1]


def test_missing_compiler_is_a_clear_error(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", "no-such-cc")
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(UserError, match="no C compiler found"):
        kernels.compiler()


def test_failing_compiler_is_a_clear_error_and_leaves_no_library(monkeypatch, tmp_path):
    monkeypatch.setenv("COSIM_KERNEL_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "false")             # a "compiler" that always fails
    with pytest.raises(UserError, match="compiling the physics kernels failed"):
        kernels.library_path()
    assert not list((tmp_path / "cache").glob("*.so*"))


def test_kernel_library_is_built_once_per_source_hash(monkeypatch, tmp_path):
    monkeypatch.setenv("COSIM_KERNEL_CACHE", str(tmp_path))
    first = kernels.library_path()
    mtime = first.stat().st_mtime_ns
    assert kernels.library_path() == first and first.stat().st_mtime_ns == mtime
    assert first.parent == tmp_path and first.name.startswith("cosim_kernels_")


# -- the rig against the monolithic oracle, identified set -----------------------------

IDENT = PARAMETER_SETS["identified"]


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


def test_identified_rig_matches_monolithic_oracle_with_both_integrators():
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
    err = {}
    for integ in ("exact", "rk4"):
        df = _rig(1e-3, integ, l0)
        T = df["vessel.T"].to_numpy()[::4]
        err[integ] = float(np.max(np.abs(T - oracle["T"])))
        if integ == "exact":
            T_exact = df["vessel.T"].to_numpy()
        else:
            assert np.max(np.abs(df["vessel.T"].to_numpy() - T_exact)) < 1e-3   # N
    assert err["exact"] < 0.02 and err["rk4"] < 0.02


# -- native and FMU: one source ---------------------------------------------------------

@pytest.fixture(scope="module")
def winch_fmu(tmp_path_factory):
    import shutil
    if shutil.which("gcc") is None:
        pytest.skip("gcc needed to build the FMU")
    from cosim.fmi.build import build_fmu, model_dirs
    d = next(p for p in model_dirs() if p.name == "motor_winch")
    return build_fmu(d, tmp_path_factory.mktemp("winch_fmu"))


@pytest.mark.parametrize("ps", SETS)
def test_native_and_fmu_take_the_same_exact_steps_bit_for_bit(winch_fmu, ps):
    from cosim.fmi import FmuComponent
    native = started("motor_winch", inputs=saturating_inputs(0.0), parameter_set=ps)
    fmu = FmuComponent(winch_fmu, "fmu", {"parameter_set": ps})
    fmu.setup_experiment(0.0)
    fmu.enter_initialization_mode()
    fmu.set(saturating_inputs(0.0))
    fmu.exit_initialization_mode()
    worst = 0.0
    for k in range(300):
        for comp in (native, fmu):
            comp.set(saturating_inputs(k * 1e-3))
            comp.do_step(k * 1e-3, 1e-3)
        a, b = np.array(native.get(WATCH)), np.array(fmu.get(WATCH))
        worst = max(worst, float(np.max(np.abs(a - b))))
    fmu.free()
    assert worst == 0.0                        # the same code, the same flags
    assert native._k.ptr.d.n_events > 0


def test_step_tables_survive_rounding_jitter_of_dt():
    """A master that computes dt = t(n+1) - t(n) passes dt off by a few ulps; the kernel
    keeps its tables (rebuilding them every step would cost ~0.5 ms) and the results
    stay those of the nominal dt."""
    runs = []
    for jitter in (0.0, 3e-12):
        c = started("motor_winch", inputs=saturating_inputs(0.0))
        rows = []
        for k in range(50):
            c.set(saturating_inputs(k * 1e-3))
            c.do_step(k * 1e-3, 1e-3 * (1.0 + (jitter if k % 2 else -jitter)))
            rows.append(c.get(STATES))
        d = c._k.ptr.d
        assert d.grid_dt == 1e-3 * (1.0 - jitter)          # the first step's, kept
        assert d.n_tables <= 8                  # once per mode visited, not per step
        runs.append(np.array(rows))
    err = np.abs(runs[1] - runs[0]).max(axis=0) / np.abs(runs[0]).max(axis=0)
    assert err.max() < 1e-7


def test_prepared_tables_leave_no_table_to_build_in_do_step():
    """prepare_step builds every reachable mode's tables at initialization (a real-time
    run must not compute matrix exponentials in its first deadlines); the steps then
    build none and give the same bits as tables built on first use."""
    runs = []
    for prepare in (False, True):
        c = started("motor_winch", inputs=saturating_inputs(0.0))
        d = c._k.ptr.d
        if prepare:
            c.prepare_step(1e-3)
            assert d.n_tables == 27            # 30 modes less the 3 with a frozen PI output
        built = d.n_tables
        rows = []
        for k in range(300):
            c.set(saturating_inputs(k * 1e-3))
            c.do_step(k * 1e-3, 1e-3)
            rows.append(c.get(STATES))
        assert d.n_events > 0
        if prepare:
            assert d.n_tables == built         # none built while stepping
        else:
            assert 0 < d.n_tables < 27
        runs.append(rows)
    assert runs[0] == runs[1]


def test_the_master_prepares_each_component_for_its_own_step():
    system = System()
    system.add("fast", registry.create("motor_winch", "fast", {}))
    system.add("slow", registry.create("force_observer", "slow", {}), step=0.004)
    ex = Execution(system, stop=0.008, base_step=0.002)
    ex.initialize()
    fast, slow = (system.entries[n].component._k.ptr.d for n in ("fast", "slow"))
    assert (fast.grid_dt, fast.n_tables) == (0.002, 27)
    assert (slow.grid_dt, slow.n_tables) == (0.004, 27)
    ex.run()
    assert (fast.n_tables, slow.n_tables) == (27, 27)


def _flow(A, x, f, t):
    """x + Gamma(t) f of the affine field with matrix A (scipy's expm)."""
    M = np.zeros((10, 10))
    M[:5, :5] = A * t
    M[:5, 5:] = np.eye(5) * t
    return x + scipy_expm(M)[:5, 5:] @ f


def test_a_located_switch_gives_the_piecewise_exact_state():
    """Steps of 10 us of the datasheet drive near its target speed with the command
    toggled every ms (so that it rings through its current limits); for each step with
    exactly one switch (into a limit and out of it), the kernel's end state against the
    piecewise-exact solution: the first mode's flow (scipy's expm) up to the switch time
    found by bisection on the mode along it (to 1e-16 s), then the next mode's flow.
    The walk locates the switch by a Hermite aim refined by Newton steps on the switch
    function's exact value: the states agree to 1e-12 of their scales (measured 1.1e-13
    over 39 switches; the former walk, which located a switch to one unit, grid / 2^10,
    with a trapezoidal correction, gave 4.9e-12)."""
    ffi, lib = kernels.load()
    p = params("datasheet")
    d = ffi.new("cosim_drive *")
    lib.cosim_drive_setup(d, motor_params(p), p.J_m, 0.0, 1)
    dt, T0 = 1e-5, 5.0
    lib.cosim_drive_prepare(d, dt)
    d.x = [5.0, p.R_a * 0.3 / p.drive_ki, 0.0, p.Kp_target * 5.0 * RPM - 1.0, 0.3]
    A, dx = ffi.new("double[25]"), ffi.new("double[5]")
    seen, worst, checked = set(), 0.0, 0
    for k in range(3000):
        u_in = 5.0 + 0.5 * ((k // 100) % 2)
        x0 = list(d.x)
        m0 = lib.cosim_drive_mode(d, x0, u_in)
        events = d.n_events
        lib.cosim_drive_step(d, u_in, T0, ffi.NULL, dt)
        if d.n_events != events + 1:
            continue
        lib.cosim_drive_matrix(d, m0, A)
        A0 = np.array(list(A)).reshape(5, 5)
        lib.cosim_drive_rhs(d, x0, u_in, T0, ffi.NULL, dx)
        f0 = np.array(list(dx))
        lo, hi = 0.0, dt                       # the mode changes once along the flow
        while hi - lo > 1e-16:
            mid = 0.5 * (lo + hi)
            if lib.cosim_drive_mode(d, list(_flow(A0, x0, f0, mid)), u_in) == m0:
                lo = mid
            else:
                hi = mid
        xs, xp = _flow(A0, x0, f0, lo), _flow(A0, x0, f0, hi + 1e-10)
        m1 = lib.cosim_drive_mode(d, list(xp), u_in)
        lib.cosim_drive_matrix(d, m1, A)
        A1 = np.array(list(A)).reshape(5, 5)
        lib.cosim_drive_rhs(d, list(xp), u_in, T0, ffi.NULL, dx)
        f1 = np.array(list(dx)) + A1 @ (xs - xp)          # the new mode's field at xs
        ref = _flow(A1, xs, f1, dt - lo)
        scale = np.array([10.0, 0.1, 10.0, 100.0, p.i_max])
        worst = max(worst, float(np.max(np.abs(np.array(list(d.x)) - ref) / scale)))
        seen.add((m0 % 5 == 0, m1 % 5 == 0))
        checked += 1
        d.x = list(ref)                        # go on from the reference
    assert checked >= 20 and {(True, False), (False, True)} <= seen   # into and out of limits
    assert worst < 1e-12, worst
