"""Exporting native components as FMI 2.0 CS FMUs with pythonfmu."""
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

import fmi_demo_types  # noqa: F401  (registers fmi_test_pi, fmi_test_gain)
from cosim import registry
from cosim.errors import UserError
from cosim.fmi import FmuComponent
from cosim.fmi.export import export_fmu


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("exported")
    return {t: export_fmu(t, out / f"{t}.fmu")
            for t in ("fmi_test_pi", "fmi_test_gain", "force_controller")}


@pytest.mark.parametrize("type_name", ["fmi_test_pi", "fmi_test_gain", "force_controller"])
def test_exported_fmu_passes_fmpy_validation(exported, type_name):
    assert validate_fmu(str(exported[type_name])) == []


def test_exported_description_keeps_units_dependencies_and_step(exported):
    md = FmuComponent(exported["fmi_test_pi"], "pi")
    v = md.description.variable
    assert v("e").unit == "N" and v("u").unit == "V"
    assert v("u").depends_on == ("e",) and v("steps").depends_on == ()
    assert md.description.default_step == 0.01 and md.can_get_and_set_state
    md.free()


def test_module_and_class_names_are_unique_per_type(exported):
    """pythonfmu imports slaves by module name: same-named modules would share code."""
    ids, scripts = set(), set()
    for path in exported.values():
        ids.add(read_model_description(str(path)).coSimulation.modelIdentifier)
        with zipfile.ZipFile(path) as z:
            scripts.add(z.read("resources/slavemodule.txt").decode())
    assert len(ids) == len(scripts) == 3


def test_two_exported_types_in_one_process_keep_their_own_code(exported):
    """Both have parameters kp and input e; each FMU must run its own class."""
    pi = FmuComponent(exported["fmi_test_pi"], "pi", {"kp": 1.0, "ki": 10.0})
    gain = FmuComponent(exported["fmi_test_gain"], "gain", {"kp": 1.0})
    for c in (pi, gain):
        c.setup_experiment(0.0)
        c.enter_initialization_mode()
        c.set({"e": 1.0})
        c.exit_initialization_mode()
        for k in range(10):
            c.do_step(k * 0.01, 0.01)
    assert abs(pi.get("u") - 2.0) < 1e-12          # 1 + 10 * 0.1
    assert gain.get("u") == 1.0
    pi.free()
    gain.free()


def _native_vs_exported(fmu_path, type_name, params, inputs, steps, dt):
    native = registry.create(type_name, "n", params)
    fmu = FmuComponent(fmu_path, "f", params)
    outs = [v.name for v in native.description.outputs if v.type.value == "Real"]
    for c in (native, fmu):
        c.setup_experiment(0.0)
        c.enter_initialization_mode()
        c.set(inputs(0.0))
        c.exit_initialization_mode()
    err = 0.0
    for k in range(steps):
        for c in (native, fmu):
            c.set(inputs(k * dt))
            c.do_step(k * dt, dt)
        err = max(err, float(np.max(np.abs(np.subtract(native.get(outs), fmu.get(outs))))))
    fmu.free()
    return err


def test_exported_force_controller_equals_native(exported):
    def inputs(t):
        return {"f_ref": 5.0 + 2.0 * np.sin(3 * t), "f_fb": 4.0 + np.cos(5 * t)}
    assert _native_vs_exported(exported["force_controller"], "force_controller", {},
                               inputs, 500, 1e-3) == 0.0


def test_exported_fmu_runs_in_fmpy(exported):
    inp = np.array([(0.0, 1.0), (1.0, 1.0)], dtype=[("time", float), ("e", float)])
    res = simulate_fmu(str(exported["fmi_test_pi"]), stop_time=0.1, output_interval=0.01,
                       input=inp, start_values={"ki": 5.0}, output=["u", "steps"])
    assert abs(res["u"][-1] - 2.5) < 1e-12 and res["steps"][-1] == 10


def test_export_unknown_type_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="unknown component type"):
        export_fmu("no_such_type", tmp_path / "x.fmu")
    with pytest.raises(UserError, match="must end in .fmu"):
        export_fmu("fmi_test_gain", tmp_path / "x.zip")


NEEDS_FILES = {"table"}   # needs a CSV path at construction; cannot be exported generically


@pytest.mark.parametrize("type_name", sorted(set(registry.types()) - NEEDS_FILES
                                             - {"fmi_test_pi", "fmi_test_gain"}))
def test_every_builtin_type_exports_to_a_valid_fmu(tmp_path, type_name):
    path = export_fmu(type_name, tmp_path / f"{type_name}.fmu")
    assert validate_fmu(str(path)) == []


def test_type_needing_a_file_gives_a_clear_error(tmp_path):
    with pytest.raises(UserError, match="table: pythonfmu could not build the FMU: .*file"):
        export_fmu("table", tmp_path / "t.fmu")


def test_exported_outputs_follow_inputs_in_initialization_mode(exported):
    """As for the native component, an output read in initialization mode reflects the inputs."""
    native = registry.create("fmi_test_gain", "n", {"kp": 3.0})
    fmu = FmuComponent(exported["fmi_test_gain"], "f", {"kp": 3.0})
    for c in (native, fmu):
        c.setup_experiment(0.0)
        c.enter_initialization_mode()
        c.set({"e": 2.0})
    assert fmu.get("u") == native.get("u") == 6.0
    fmu.free()


def test_a_start_value_set_before_initialization_is_checked_when_it_starts(tmp_path):
    """A component that reads a parameter in check_parameters (MoorDyn's line file):
    its exported FMU gives the native outputs in initialization mode (a host such as
    cosim reads outputs there), the file given only as a start value."""
    from pathlib import Path
    line = str(Path(__file__).resolve().parents[2] / "scenarios/mooring/fpso_line.txt")
    params = {"file": line, "scale": 70.0}
    fmu = FmuComponent(export_fmu("moordyn_mooring", tmp_path / "m.fmu"), "f", params)
    native = registry.create("moordyn_mooring", "n", params)
    for c in (native, fmu):
        c.setup_experiment(0.0)
        c.enter_initialization_mode()
    assert fmu.get("f_ref") == native.get("f_ref") > 0.0
    fmu.free()


_HOST_WITHOUT_COSIM = r'''
import sys
sys.meta_path[:] = [f for f in sys.meta_path if "__editable__" not in repr(f)]
sys.path_hooks[:] = [h for h in sys.path_hooks if "__editable__" not in repr(h)]
sys.path_importer_cache.clear()
sys.path[:] = [p for p in sys.path if not p.startswith(("/work/main", sys.argv[1]))]
try:
    import cosim
except ImportError:
    pass
else:
    raise SystemExit(f"the host can import cosim from {cosim.__file__}")
from fmpy import simulate_fmu
# fmpy unpacks each FMU into a temporary folder and removes it after the run
a = simulate_fmu(sys.argv[2], stop_time=0.05, output_interval=0.01,
                 start_values={"k": 3.0, "u": 1.5}, output=["y"])
b = simulate_fmu(sys.argv[3], stop_time=0.05, output_interval=0.01,
                 start_values={"f_ref": 2.0}, output=["u"])
c = simulate_fmu(sys.argv[2], stop_time=0.05, output_interval=0.01,
                 start_values={"k": -1.0, "u": 2.0}, output=["y"])
print(len(a), len(b), len(c), repr(float(a["y"][-1])), repr(float(b["u"][-1])),
      repr(float(c["y"][-1])))
'''


def _run_host(tmp_path, gain, ctrl, after=""):
    """The host script (plus ``after``) in a fresh Python that cannot import cosim."""
    import os
    import subprocess
    import sys
    from pathlib import Path
    here = str(Path(__file__).resolve().parents[2])
    return subprocess.run([sys.executable, "-c", _HOST_WITHOUT_COSIM + after, here,
                           str(gain), str(ctrl)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path,
                          env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})


def _host_outputs(res):
    assert res.returncode == 0, res.stderr[-3000:]
    n_a, n_b, n_c, y_a, u_b, y_c = res.stdout.split()
    assert (n_a, n_b, n_c) == ("6", "6", "6")
    assert (float(y_a), float(y_c)) == (4.5, -2.0)       # y = k u
    return float(u_b)


def test_each_exported_fmu_is_self_contained_in_a_host_without_cosim(tmp_path):
    """Two exported FMUs, one after the other in one host process that cannot import
    cosim: the second must not depend on the first one's (removed) unpacked folder."""
    gain = export_fmu("gain", tmp_path / "gain.fmu")
    ctrl = export_fmu("force_controller", tmp_path / "ctrl.fmu")
    u_b = _host_outputs(_run_host(tmp_path, gain, ctrl))
    # the controller in the host without cosim equals the same FMU run here
    ref = simulate_fmu(str(ctrl), stop_time=0.05, output_interval=0.01,
                       start_values={"f_ref": 2.0}, output=["u"])
    assert u_b == float(ref["u"][-1]) != 0.0


# Unloaded at process exit after the FMU binaries loaded before it, it then allocates:
# glibc checks its free lists on the way, so a heap corrupted during exit (the freed
# block pythonfmu's export library wrote into, see cosim.fmi.export) aborts every time
# instead of only when a later free happens to touch it.
_HEAP_PROBE_C = r"""
#include <stdlib.h>
__attribute__((destructor)) static void cosim_heap_probe(void)
{
    void *small[32];
    for (int i = 0; i < 32; i++) small[i] = malloc(120);
    void *big = malloc(100000);
    for (int i = 0; i < 32; i++) free(small[i]);
    free(big);
}
"""


def test_the_host_exits_cleanly_every_time(tmp_path):
    """The host runs its FMUs and exits with status 0, run after run: pythonfmu's
    library must not corrupt the heap at exit (it did: SIGABRT, "corrupted double-linked
    list", after all output was printed)."""
    import subprocess
    from cosim.models.kernels import compiler
    probe_c = tmp_path / "probe.c"
    probe_c.write_text(_HEAP_PROBE_C)
    probe = tmp_path / "probe.so"
    subprocess.run([*compiler().split(), "-shared", "-fPIC", "-O1", str(probe_c), "-o",
                    str(probe)], check=True, capture_output=True)
    gain = export_fmu("gain", tmp_path / "gain.fmu")
    ctrl = export_fmu("force_controller", tmp_path / "ctrl.fmu")
    after = f"\nimport ctypes\nctypes.CDLL({str(probe)!r})\n"
    for _ in range(5):
        _host_outputs(_run_host(tmp_path, gain, ctrl, after))


def test_the_same_exported_fmu_again_after_its_first_folder_is_gone(tmp_path):
    """lookup_mooring finds its bundled table through its module path: a second instance,
    unpacked elsewhere after the first was freed, must use its own copy."""
    fmu = export_fmu("lookup_mooring", tmp_path / "m.fmu")
    native = registry.create("lookup_mooring", "n", {})
    values = []
    for _ in range(2):
        c = FmuComponent(fmu, "m")
        c.setup_experiment(0.0)
        c.enter_initialization_mode()
        c.set({"heave": 0.01, "heave_rate": 0.1})
        c.exit_initialization_mode()
        values.append(c.get("f_ref"))
        c.free()                          # removes this instance's unpacked folder
    native.setup_experiment(0.0)
    native.enter_initialization_mode()
    native.set({"heave": 0.01, "heave_rate": 0.1})
    native.exit_initialization_mode()
    assert values == [native.get("f_ref")] * 2
