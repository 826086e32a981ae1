"""The shipped C FMUs: valid, generated from the Python variable lists, and equal to the
native components bit for bit.

The FMUs are built from source by the session fixture (the same build function as
``python tools/build_fmus.py``). Native component and FMU run the same physics kernel
(cosim/models/kernels/) with the same compiler flags; the equality test drives both with
the same inputs and steps and compares every output and local at every step - it fails
if the build diverges (other flags, another source).
"""
import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from cosim import registry
from cosim.component import Causality, VarType
from cosim.fmi import FmuComponent
from cosim.fmi.build import generate, load_spec, model_dirs

SHIPPED = [d.name for d in model_dirs()]
FILES = [f"{n}{s}.fmu" for n in SHIPPED for s in ("", "_fmi3")]


def test_expected_models_are_shipped():
    assert {"heave_vessel", "motor_winch", "lag"} <= set(SHIPPED)


@pytest.mark.parametrize("name", FILES)
def test_shipped_fmu_passes_fmpy_validation(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / name)) == []


@pytest.mark.parametrize("model", SHIPPED)
def test_checked_in_generated_files_are_up_to_date(model):
    """vars.h and modelDescription.xml are regenerated from the variable list; no drift."""
    stale = generate(load_spec(model_dirs()[SHIPPED.index(model)]), check=True)
    assert not stale, f"out of date: {stale}; run python tools/build_fmus.py"


@pytest.mark.parametrize("model", ["heave_vessel", "motor_winch"])
@pytest.mark.parametrize("suffix", ["", "_fmi3"])
def test_fmu_interface_equals_python_twin(fmu_dir, model, suffix):
    native = registry.describe(model)
    c = FmuComponent(fmu_dir / f"{model}{suffix}.fmu", "x")
    fmu = {v.name: v for v in c.description.variables if v.causality != Causality.INDEPENDENT}
    assert list(fmu) == [v.name for v in native.variables]
    for v in native.variables:
        f = fmu[v.name]
        assert (f.vr, f.type, f.causality, f.variability, f.unit, f.depends_on) == \
            (v.vr, v.type, v.causality, v.variability, v.unit, v.depends_on), v.name
        same_start = (f.start == v.start or
                      (isinstance(v.start, float) and math.isnan(v.start) and math.isnan(f.start)))
        assert same_start, (v.name, f.start, v.start)
    assert c.description.default_step == 0.001
    c.free()


def _twin_run(fmu_path, type_name, params, inputs, steps, dt):
    """Max |native - FMU| over all Real outputs and locals, every step; and the final outputs."""
    native = registry.create(type_name, "native", params)
    fmu = FmuComponent(fmu_path, "fmu", params)
    md = native.description
    watch = [v for v in md.variables if v.type == VarType.REAL
             and v.causality in (Causality.OUTPUT, Causality.LOCAL)]
    vrs = [v.vr for v in watch]
    in_vrs = [md.variable(k).vr for k in inputs(0.0)]
    for c in (native, fmu):
        c.setup_experiment(0.0)
        c.enter_initialization_mode()
        c.set_real(in_vrs, list(inputs(0.0).values()))
    # outputs read in initialization mode (after the inputs changed) agree too
    err = np.max(np.abs(np.subtract(native.get_real(vrs), fmu.get_real(vrs))))
    for c in (native, fmu):
        c.exit_initialization_mode()
    for k in range(steps):
        t = k * dt
        u = list(inputs(t).values())
        for c in (native, fmu):
            c.set_real(in_vrs, u)
            c.do_step(t, dt)
        a, b = native.get_real(vrs), fmu.get_real(vrs)
        err = max(err, float(np.max(np.abs(np.subtract(a, b)))))
    fmu.free()
    return err, dict(zip([v.name for v in watch], a))


def vessel_inputs(t):
    return {"z_osc": 0.5 + 0.057 * math.sin(2 * math.pi * t / 1.55),
            "l_w": 0.004 + 0.006 * math.sin(9.0 * t), "v_w": 0.054 * math.cos(9.0 * t)}


def winch_inputs(t):
    return {"u": 4.0 * math.sin(6.0 * t) + (12.0 if 0.8 < t < 0.9 else 0.0),  # saturates
            "T": max(0.0, 6.0 + 8.0 * math.sin(11.0 * t))}


@pytest.mark.parametrize("suffix", ["", "_fmi3"])
@pytest.mark.parametrize("params", [{"m": 0.0}, {"m": 0.64}], ids=["case1", "case2"])
def test_vessel_fmu_equals_python_twin(fmu_dir, suffix, params):
    err, final = _twin_run(fmu_dir / f"heave_vessel{suffix}.fmu", "heave_vessel", params,
                           vessel_inputs, 2000, 1e-3)
    assert err == 0.0
    assert final["x"] != 0.0


def test_vessel_twin_covers_slack(fmu_dir):
    """The line goes slack and re-engages in this run (both branches are compared)."""
    seen = set()

    def inputs(t):
        return {"z_osc": 0.5 + 0.2 * math.sin(8.0 * t), "l_w": 0.0, "v_w": 0.0}
    native = registry.create("heave_vessel", "n", {"m": 0.64})
    native.setup_experiment(0.0)
    native.enter_initialization_mode()
    native.exit_initialization_mode()
    for k in range(1500):
        native.set(inputs(k * 1e-3))
        native.do_step(k * 1e-3, 1e-3)
        seen.add(native.get("slack"))
    assert seen == {0.0, 1.0}
    err, _ = _twin_run(fmu_dir / "heave_vessel.fmu", "heave_vessel", {"m": 0.64}, inputs,
                       1500, 1e-3)
    assert err == 0.0


@pytest.mark.parametrize("suffix", ["", "_fmi3"])
@pytest.mark.parametrize("params", [{}, {"parameter_set": "identified"},
                                    {"parameter_set": "identified", "R_a": 0.5, "l_start": 0.01}],
                         ids=["datasheet", "identified", "override"])
def test_winch_fmu_equals_python_twin(fmu_dir, suffix, params):
    err, final = _twin_run(fmu_dir / f"motor_winch{suffix}.fmu", "motor_winch", params,
                           winch_inputs, 1000, 1e-3)
    assert err == 0.0
    assert abs(final["w"]) > 0.0


def test_winch_fmu_resolves_parameter_set_like_python(fmu_dir):
    native = registry.create("motor_winch", "n", {"parameter_set": "identified"})
    fmu = FmuComponent(fmu_dir / "motor_winch.fmu", "f", {"parameter_set": "identified"})
    for c in (native, fmu):
        c.setup_experiment(0.0)
        c.enter_initialization_mode()
        c.exit_initialization_mode()
    names = ["R_a", "K_T", "J_m", "shaft_ratio", "max_substep", "drive_kp"]
    assert fmu.get(names) == native.get(names)
    fmu.free()


def test_winch_fmu_bad_parameter_set_is_a_clear_error(fmu_dir):
    from cosim.component import ComponentError
    fmu = FmuComponent(fmu_dir / "motor_winch.fmu", "winch", {"parameter_set": "nominal"})
    fmu.setup_experiment(0.0)
    fmu.enter_initialization_mode()
    with pytest.raises(ComponentError, match="parameter_set must be one of datasheet, identified"):
        fmu.exit_initialization_mode()
    fmu.free()
