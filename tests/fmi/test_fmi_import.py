"""Importing FMUs: cosim's FmuComponent against fmpy.simulate_fmu (the oracle), FMI 2 and 3.

The 'ticker' FMU is hand-written (tests/fmi/fmus_src/ticker), independent of cosim's
C framework: feed-through gain, integrator reset by periodic time events, Integer,
Boolean and String variables, declaredType units, overlapping FMI 2 value references.
"""
import logging

import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim.component import Causality, VarType
from cosim.fmi import FmuComponent

STEP = 0.01
STOP = 1.0
T_SWITCH = 0.45          # the input steps from U0 to U1 here
U0, U1 = 1.5, -0.5
OUTPUTS = ["y", "x", "n", "flag"]


def u_of(t):
    return U1 if t >= T_SWITCH - 1e-12 else U0


def oracle(path):
    """fmpy's own co-simulation loop with the same piecewise-constant input."""
    inp = np.array([(0.0, U0), (T_SWITCH, U0), (T_SWITCH, U1), (STOP, U1)],
                   dtype=[("time", float), ("u", float)])
    return simulate_fmu(str(path), stop_time=STOP, output_interval=STEP, input=inp,
                        start_values={"k": 3.0}, output=OUTPUTS)


def by_hand(path):
    """The same experiment stepped by hand through cosim's adapter (fmpy's time grid)."""
    c = FmuComponent(path, "tk", {"k": 3.0})
    md = c.description
    u = md.variable("u").vr
    reals = [md.variable(n).vr for n in ("y", "x")]
    n_vr, flag_vr = md.variable("n").vr, md.variable("flag").vr
    c.setup_experiment(0.0, STOP)
    c.enter_initialization_mode()
    c.set_real([u], [u_of(0.0)])
    c.exit_initialization_mode()
    rows, t, k = [], 0.0, 0
    while True:
        rows.append((t, *c.get_real(reals), c.get_integer([n_vr])[0], c.get_boolean([flag_vr])[0]))
        if t >= STOP - 1e-12:
            break
        t_next = (k + 1) * STEP
        c.set_real([u], [u_of(t)])
        c.do_step(t, t_next - t)
        t, k = t_next, k + 1
    c.terminate()
    c.free()
    return np.array(rows)


@pytest.mark.parametrize("version", [2, 3])
def test_hand_loop_matches_simulate_fmu(ticker, version):
    ref = oracle(ticker[version])
    got = by_hand(ticker[version])
    assert len(got) == len(ref) == 101
    np.testing.assert_allclose(got[:, 0], ref["time"], atol=1e-12)
    for j, name in enumerate(OUTPUTS, start=1):
        np.testing.assert_allclose(got[:, j], ref[name].astype(float), atol=1e-12, err_msg=name)
    assert ref["n"][-1] == 3 and got[-1, 3] == 3          # events at 0.3, 0.6, 0.9
    assert abs(got[-1, 2] - U1 * 0.1) < 1e-12               # x restarted at 0.9


def _master_run(path, outputs):
    from cosim import registry
    from cosim.master import Execution, System
    from cosim.observers import MemoryRecorder

    system = System()
    system.add("src", registry.create("step", "src", {"initial": U0, "final": U1,
                                                      "step_time": T_SWITCH}))
    system.add("tk", FmuComponent(path, "tk", {"k": 3.0}))
    system.connect("src.y", "tk.u")
    ex = Execution(system, algorithm="jacobi", base_step=STEP, stop=STOP)
    rec = MemoryRecorder([f"tk.{n}" for n in outputs])
    ex.add_observer(rec)
    result = ex.run()
    assert result.status == "completed", result.error
    system.component("tk").free()
    df = rec.frame()
    ref = oracle(path)
    np.testing.assert_allclose(df["time"], ref["time"], atol=1e-12)
    for name in outputs:
        np.testing.assert_allclose(df[f"tk.{name}"].astype(float), ref[name].astype(float),
                                   atol=1e-12, err_msg=name)


@pytest.mark.parametrize("version", [2, 3])
def test_master_run_matches_simulate_fmu(ticker, version):
    """The FMU stepped by cosim's master (Jacobi, integer-ns time) next to a native step source."""
    _master_run(ticker[version], OUTPUTS)   # FMI 2: Real, Integer, Boolean vrs overlap


@pytest.mark.parametrize("version", [2, 3])
def test_model_description(ticker, version):
    c = FmuComponent(ticker[version], "tk")
    md = c.description
    v = md.variable
    assert md.type_name == "ticker" and md.default_step == 0.01
    assert v("u").unit == "m/s" and v("y").unit == "m/s"     # from declaredType Speed
    assert v("x").unit == "m" and v("period").unit == "s"
    assert v("y").depends_on == ("u",)                         # feed-through declared
    assert v("x").depends_on == ()                             # declared empty
    assert v("n").depends_on is None                           # not declared: unknown
    assert v("k").causality == Causality.PARAMETER and v("k").variability.value == "tunable"
    assert v("n").type == VarType.INTEGER and v("flag").type == VarType.BOOLEAN
    assert v("label").type == VarType.STRING and v("label").start == "ticker"
    assert v("period").start == 0.3 and v("flag").start is False
    if version == 2:   # FMI 2 value references overlap between types
        assert v("n").vr == v("flag").vr == v("label").vr == v("k").vr == 0
    else:
        assert v("time").causality == Causality.INDEPENDENT
    c.free()


@pytest.mark.parametrize("version", [2, 3])
def test_strings_and_parameters(ticker, version):
    c = FmuComponent(ticker[version], "tk", {"label": "hello", "k": 4, "period": "0.25"})
    assert c.get(["label", "k", "period"]) == ["hello", 4.0, 0.25]
    c.set_string([c.description.variable("label").vr], ["again"])
    assert c.get("label") == "again"
    c.free()


def test_prepared_reader_writer(fmu_dir):
    """reader/writer make one C call per type; values go through in both directions."""
    c = FmuComponent(fmu_dir / "lag.fmu", "lag", {"T": 0.01})
    md = c.description
    w = c.writer(VarType.REAL, [md.variable("u").vr])
    r = c.reader(VarType.REAL, [md.variable("y").vr, md.variable("T").vr])
    c.setup_experiment()
    c.enter_initialization_mode()
    w([2.0])
    c.exit_initialization_mode()
    for k in range(1000):
        c.do_step(k * 1e-3, 1e-3)
    y, T = r()
    assert T == 0.01 and abs(y - 2.0) < 1e-9
    c.free()


@pytest.mark.parametrize("name", ["lag.fmu", "lag_fmi3.fmu"])
def test_get_set_state_rolls_back(fmu_dir, name):
    c = FmuComponent(fmu_dir / name, "lag")
    assert c.can_get_and_set_state
    c.setup_experiment()
    c.enter_initialization_mode()
    c.set({"u": 1.0})
    c.exit_initialization_mode()
    c.do_step(0.0, 0.01)
    assert bool(c._step_args[3].value)        # no snapshot yet: no rollback is promised
    s = c.get_state()
    assert not c._step_args[3].value          # withdrawn once a snapshot exists
    y1 = c.get("y")
    c.do_step(0.01, 0.01)
    y2 = c.get("y")
    c.set_state(s)
    assert c.get("y") == y1 and c.time == 0.01
    c.do_step(0.01, 0.01)
    assert c.get("y") == y2
    c.free()


def test_state_unsupported_is_a_clear_error(ticker):
    from cosim.component import ComponentError
    c = FmuComponent(ticker[2], "tk")
    with pytest.raises(ComponentError, match="cannot get/set its state"):
        c.get_state()
    c.free()


def test_fmu_log_messages_reach_python_logging(ticker, caplog):
    with caplog.at_level(logging.DEBUG, logger="cosim.fmi"):
        c = FmuComponent(ticker[2], "tk7")   # debug on -> loggingOn; the ticker logs then
    assert any(r.name == "cosim.fmi" and "instantiated tk7" in r.getMessage()
               for r in caplog.records)
    with caplog.at_level(logging.ERROR, logger="cosim.fmi"):
        with pytest.raises(Exception):
            c.set_real([4], [1.0])                         # y is an output
    assert any(r.levelno == logging.ERROR and "cannot be set" in r.getMessage()
               for r in caplog.records)
    c.free()


def test_free_removes_unpacked_files(fmu_dir):
    c = FmuComponent(fmu_dir / "lag.fmu", "lag")
    d = c.unzip_dir
    assert d.exists()
    c.free()
    c.free()                     # idempotent
    assert not d.exists()


@pytest.mark.parametrize("name", ["heave_vessel.fmu", "heave_vessel_fmi3.fmu"])
def test_instances_of_one_fmu_are_independent(fmu_dir, name):
    a = FmuComponent(fmu_dir / name, "a", {"k1": 50.0})
    b = FmuComponent(fmu_dir / name, "b", {"k1": 80.0})
    for c in (a, b):
        c.setup_experiment(0.0)
        c.enter_initialization_mode()
        c.set({"l_w": 0.01})
        c.exit_initialization_mode()
    ta, tb = a.get("T"), b.get("T")
    assert ta > 0 and tb > ta                    # stiffer spring, more tension
    a.free()
    assert b.get("T") == tb                      # freeing one leaves the other alive
    b.free()


def test_fmi3_log_messages_reach_python_logging(ticker, caplog):
    c = FmuComponent(ticker[3], "tk3", {"fail_time": 0.0})
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    with caplog.at_level(logging.ERROR, logger="cosim.fmi"):
        with pytest.raises(Exception, match="simulated failure"):
            c.do_step(0.0, 0.01)
    assert [r.levelno for r in caplog.records if r.name == "cosim.fmi"] == [logging.ERROR]
    assert "tk3 [Error]" in caplog.records[-1].getMessage()
    c.free()


def test_fmi3_independent_time_is_readable(fmu_dir):
    c = FmuComponent(fmu_dir / "lag_fmi3.fmu", "lag")
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    for k in range(3):
        c.do_step(k * 0.25, 0.25)
    assert c.get("time") == 0.75
    c.free()
