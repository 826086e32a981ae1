"""The shipped FMUs in a real external FMI host: libcosim (Open Simulation Platform) via libcosimpy.

Vessel and winch are connected as in the rig (winch.l_w, winch.v_w -> vessel; vessel.T ->
winch), the winch command steps at 0.5 s; libcosim's fixed-step algorithm (all slaves
step, then outputs are transferred) is compared with cosim's Jacobi master on the same FMUs.
"""
import numpy as np
import pytest

try:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
except Exception as e:  # pragma: no cover - reported, not hidden
    print(f"libcosimpy cannot be imported: {type(e).__name__}: {e}")
    pytest.skip(f"libcosimpy cannot be imported: {e}", allow_module_level=True)

from cosim.fmi import FmuComponent
from cosim.master import Execution, System
from cosim.observers import MemoryRecorder

STEP_NS = 1_000_000
N_STEPS = 1000
N_SWITCH = 500
U0, U1 = 0.2, -0.1
WIRES = [("winch", "l_w", "vessel", "l_w"), ("winch", "v_w", "vessel", "v_w"),
         ("vessel", "T", "winch", "T")]
WATCH = [("vessel", "T"), ("vessel", "x"), ("vessel", "v"), ("winch", "l_w"),
         ("winch", "i"), ("winch", "w")]
START = {("winch", "u"): U0, ("vessel", "z_osc"): 0.5}


def run_libcosim(files, vr):
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(STEP_NS)
    idx = {n: ex.add_local_slave(CosimLocalSlave(fmu_path=str(f), instance_name=n))
           for n, f in files.items()}
    for a, av, b, bv in WIRES:
        ex.connect_real_variables(idx[a], vr[a, av], idx[b], vr[b, bv])
    for (n, v), value in START.items():
        ex.real_initial_value(idx[n], vr[n, v], value)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    over = CosimManipulator.create_override()
    ex.add_manipulator(over)
    rows = []
    for k in range(N_STEPS):
        if k == N_SWITCH:
            over.slave_real_values(idx["winch"], [vr["winch", "u"]], [U1])
        assert ex.step(1)
        rows.append([obs.last_real_values(idx[n], [vr[n, v]])[0] for n, v in WATCH])
    return np.array(rows)


def run_cosim(files):
    system = System()
    for n, f in files.items():
        system.add(n, FmuComponent(f, n, {k[1]: v for k, v in START.items() if k[0] == n}))
    for a, av, b, bv in WIRES:
        system.connect(f"{a}.{av}", f"{b}.{bv}")
    ex = Execution(system, algorithm="jacobi", base_step=STEP_NS / 1e9, stop=N_STEPS * STEP_NS / 1e9)
    rec = MemoryRecorder([f"{n}.{v}" for n, v in WATCH])
    ex.add_observer(rec)
    assert ex.run(until=N_SWITCH * STEP_NS / 1e9).status == "completed"
    system.component("winch").set({"u": U1})
    result = ex.run()
    assert result.status == "completed", result.error
    return rec.frame().iloc[1:][[f"{n}.{v}" for n, v in WATCH]].to_numpy()


@pytest.mark.parametrize("case", [{"m": 0.0}, {"m": 0.64, "x0": 0.93}], ids=["case1", "case2"])
def test_shipped_fmus_in_libcosim_match_cosim(fmu_dir, case):
    files = {"winch": fmu_dir / "motor_winch.fmu", "vessel": fmu_dir / "heave_vessel.fmu"}
    START.update({("vessel", k): v for k, v in case.items()})
    try:
        probe = {n: FmuComponent(f, n) for n, f in files.items()}
        vr = {(n, v.name): v.vr for n, c in probe.items() for v in c.description.variables}
        for c in probe.values():
            c.free()
        ref = run_libcosim(files, vr)
        got = run_cosim(files)
    finally:
        for k in case:
            del START[("vessel", k)]
    assert ref.shape == got.shape == (N_STEPS, len(WATCH))
    assert np.all(np.isfinite(ref)) and np.ptp(ref[:, 0]) > 0.1       # tension varies
    scale = np.maximum(np.abs(ref).max(axis=0), 1e-12)
    rel = np.abs(got - ref).max(axis=0) / scale
    assert rel.max() < 1e-9, dict(zip(WATCH, rel))


def test_case1_rig_entirely_in_libcosim_matches_cosim(fmu_dir, tmp_path):
    """The whole case-1 loop in libcosim: the C plant FMUs plus every other component of
    scenarios/case1_lookup.yaml exported with ``cosim fmu export`` (pythonfmu), against
    cosim's native run of the same scenario with the same (Jacobi) algorithm."""
    import re
    from pathlib import Path

    import yaml

    from cosim.component import VarType
    from cosim.fmi.export import export_fmu
    from cosim.scenario import build, load

    stop = 2.0
    src = Path(__file__).resolve().parents[2] / "scenarios" / "case1_lookup.yaml"
    sc = yaml.safe_load(src.read_text())
    plant = {"vessel": "heave_vessel", "winch": "motor_winch"}
    files = {n: fmu_dir / f"{plant[n]}.fmu" if n in plant else
             export_fmu(spec["type"], tmp_path / f"{spec['type']}.fmu")
             for n, spec in sc["components"].items()}
    desc = {}
    for n, f in files.items():
        c = FmuComponent(f, n)
        desc[n] = c.description
        c.free()
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(STEP_NS)
    idx = {n: ex.add_local_slave(CosimLocalSlave(fmu_path=str(f), instance_name=n))
           for n, f in files.items()}
    for n, spec in sc["components"].items():
        for k, value in (spec.get("parameters") or {}).items():
            var = desc[n].variable(k)
            setter, conv = {VarType.REAL: (ex.real_initial_value, float),
                            VarType.INTEGER: (ex.integer_initial_value, int),
                            VarType.BOOLEAN: (ex.boolean_initial_value, bool),
                            VarType.STRING: (ex.string_initial_value, str)}[var.type]
            assert setter(idx[n], var.vr, conv(value)), (n, k)
    for conn in sc["connections"]:
        (a, av), (b, bv) = (end.strip().split(".") for end in conn.split("->"))
        ex.connect_real_variables(idx[a], desc[a].variable(av).vr, idx[b], desc[b].variable(bv).vr)
    watch = [("vessel", "T"), ("ring", "f_meas"), ("observer", "f_hat"), ("ctrl", "u"),
             ("mooring", "f_ref"), ("winch", "i")]
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    rows = []
    for _ in range(int(round(stop * 1e9 / STEP_NS))):
        assert ex.step(1)
        rows.append([obs.last_real_values(idx[n], [desc[n].variable(v).vr])[0] for n, v in watch])
    ref = np.array(rows)

    text = src.read_text().replace("algorithm: gauss-seidel", "algorithm: jacobi")
    text = re.sub(r"(?m)^stop: .*$", f"stop: {stop}", text)
    native = tmp_path / "case1_jacobi.yaml"
    native.write_text(text.replace("file: ", f"file: {src.parent}/"))
    execution = build(*load(native))
    rec = MemoryRecorder([f"{n}.{v}" for n, v in watch])
    execution.add_observer(rec)
    result = execution.run()
    assert result.status == "completed", result.error
    got = rec.frame().iloc[1:][[f"{n}.{v}" for n, v in watch]].to_numpy()
    assert got.shape == ref.shape and np.ptp(ref[:, 0]) > 1.0
    # libcosim hands the FMUs dt = t(n+1) - t(n) computed in double, cosim dt = h: the step
    # sizes differ in the last bits, which the stiff current loop amplifies to ~1e-9 relative
    rel = np.abs(got - ref).max(axis=0) / np.maximum(np.abs(ref).max(axis=0), 1e-12)
    assert rel.max() < 1e-8, dict(zip(watch, rel))
    assert np.abs(got - ref)[:, :5].max() < 1e-12          # forces and command: to rounding
