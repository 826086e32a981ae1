"""FMU edge cases against fmpy's ``simulate_fmu`` as the oracle (hand-written ``stopper`` FMU)."""

import json
import zipfile

import fmpy
import numpy as np
import pandas as pd
import pytest

from cosim.cli import main
from cosim.errors import UserError
from cosim.fmi import FmuComponent
from cosim.fmi.importer import read_description
from cosim.master import Execution, System
from cosim.observers import MemoryRecorder

from fmi_test_fmus import build_test_fmu


def _run(path, stop_at, stop=1.0, step=0.1):
    system = System()
    system.add("s", FmuComponent(path, "s", {"stop_at": stop_at}))
    ex = Execution(system, base_step=step, stop=stop)
    rec = MemoryRecorder(["s.x", "s.n"])
    ex.add_observer(rec)
    return ex.run(), rec.frame()


@pytest.mark.parametrize("version", [2, 3])
def test_an_fmu_that_asks_to_terminate_ends_the_run_normally_like_fmpy(stopper, version):
    ref = fmpy.simulate_fmu(str(stopper[version]), stop_time=1.0, output_interval=0.1,
                            start_values={"stop_at": 0.35}, output=["x", "n"])
    result, df = _run(stopper[version], 0.35)
    assert result.status == "completed" and result.exit_code == 0, result.error
    assert "component 's' ended the simulation" in " ".join(result.warnings)
    # FMI 3 finishes the step that reaches stop_at (0.4), FMI 2 stops at stop_at (0.35)
    assert result.t_end == pytest.approx(ref["time"][-1], abs=1e-12)
    assert np.allclose(df["time"], ref["time"], atol=1e-12)
    assert np.allclose(df["s.x"], ref["x"], atol=1e-12)
    assert list(df["s.n"]) == list(ref["n"])   # the last sample is recorded


def test_a_terminate_request_in_a_scenario_exits_0_with_the_last_sample(stopper, tmp_path,
                                                                       capsys):
    p = tmp_path / "s.yaml"
    p.write_text(f"stop: 1.0\nbase_step: 0.1\ncomponents:\n  s:\n    fmu: {stopper[3]}\n"
                 f"    parameters: {{stop_at: 0.35}}\n")
    assert main(["run", str(p), "-o", str(tmp_path / "out"), "--json"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["t_end"] == pytest.approx(0.4)
    df = pd.read_parquet(summary["recording"])
    assert list(df["time"].round(9)) == [0.0, 0.1, 0.2, 0.3, 0.4]
    assert df["s.x"].iloc[-1] == pytest.approx(0.4)


@pytest.mark.parametrize("version, name, value, message", [
    (3, "offset", 300, "300 is out of range for 'offset': Int8 range is -128 .. 127"),
    (3, "offset", -129, "Int8 range is -128 .. 127"),
    (3, "n_buf", -1, "UInt64 range is 0 .. 18446744073709551615"),
    (2, "offset", 101, "101 is out of range for 'offset': declared min/max is -5 .. 100"),
    (2, "offset", 2**31, "declared min/max is -5 .. 100"),
])
def test_out_of_range_integer_parameters_are_refused(stopper, version, name, value, message):
    with pytest.raises(UserError, match=message) as e:
        FmuComponent(stopper[version], "s", {name: value})
    assert e.value.where.endswith(f"parameters.{name}")


@pytest.mark.parametrize("version, vr, bad", [(3, 6, 300), (2, 0, 101), (2, 0, -2**31 - 1)])
def test_out_of_range_integers_are_refused_at_run_time_too(stopper, version, vr, bad):
    """Events, connections and remote sets go through set_integer: no silent wrap there."""
    from cosim.component import ComponentError
    c = FmuComponent(stopper[version], "s")
    try:
        with pytest.raises(ComponentError, match=f"{bad} is out of range for 'offset'"):
            c.set_integer([vr], [bad])
        c.set_integer([vr], [-5])
        assert c.get_integer([vr]) == [-5]
    finally:
        c.free()


def test_in_range_integer_parameters_are_set_exactly(stopper):
    c = FmuComponent(stopper[3], "s", {"offset": -128})
    try:
        assert c.get_integer([6]) == [-128]
    finally:
        c.free()


def test_structural_parameters_are_set_in_configuration_mode(stopper):
    # the FMU refuses n_buf outside configuration mode (the FMI 3 rule; fmpy 0.3.32's
    # simulate_fmu breaks it and fails here), and reports buf_len = n_buf
    c = FmuComponent(stopper[3], "s", {"n_buf": 7, "offset": 1})
    try:
        c.setup_experiment(0.0)
        c.enter_initialization_mode()
        c.exit_initialization_mode()
        assert c.get_real([8]) == [7.0]
        assert c.get_integer([6]) == [1]
    finally:
        c.free()


def test_aliases_have_the_dependencies_of_the_variable_they_alias(stopper):
    md, _ = read_description(stopper[3])
    deps = {v.name: v.depends_on for v in md.variables if v.causality.value == "output"}
    assert deps["x_alias"] == deps["x"] == ()
    assert deps["y_alias"] == deps["y"] == ("u",)


def _edited(tmp_path, version, old, new, name="stopper"):
    def edit(xml):
        assert old in xml
        return xml.replace(old, new)
    out = tmp_path / f"{abs(hash((old, new)))}"
    out.mkdir()
    return build_test_fmu(name, version, out, edit)


def test_array_variables_are_refused_not_skipped(tmp_path):
    path = _edited(tmp_path, 3, '<Float64 name="buf_len"',
                   '<Float64 name="arr" valueReference="9" causality="output"><Dimension '
                   'start="2"/></Float64>\n    <Float64 name="buf_len"')
    with pytest.raises(UserError, match="array variables .* not supported: arr"):
        read_description(path)


def test_a_scheduled_execution_fmu_is_called_what_it_is(tmp_path):
    path = _edited(tmp_path, 3, "<CoSimulation ", "<ScheduledExecution ")
    with pytest.raises(UserError, match="it is scheduled execution only") as e:
        read_description(path)
    assert "model exchange" not in e.value.message


@pytest.mark.parametrize("version", [2, 3])
def test_an_instantiate_failure_is_bad_input_at_the_fmu(tmp_path, version, capsys):
    token = "{5d0b6f51-7c0e-4d38-9a4f-0c1d2e3f4a5%d}" % version
    path = _edited(tmp_path, version, token, token.replace("5d0b", "0000"))
    with pytest.raises(UserError, match="returned no instance") as e:
        FmuComponent(path, "s")
    assert e.value.where == str(path)
    p = tmp_path / "s.yaml"
    p.write_text(f"stop: 1.0\nbase_step: 0.1\ncomponents:\n  s:\n    fmu: {path}\n")
    assert main(["run", str(p), "-o", str(tmp_path / "out")]) == 2
    assert "returned no instance" in capsys.readouterr().err


def test_fmu_validate_checks_what_it_can_run_here(stopper, tmp_path, capsys):
    assert main(["fmu", "validate", str(stopper[2]), str(stopper[3])]) == 0
    assert capsys.readouterr().out.count(": valid") == 2
    wrong = _edited(tmp_path, 2, "{5d0b6f51", "{00006f51")
    me = _edited(tmp_path, 2, '<CoSimulation modelIdentifier="stopper" '
                 'canHandleVariableCommunicationStepSize="true"/>',
                 '<ModelExchange modelIdentifier="stopper"/>')
    nobin = tmp_path / "nobin.fmu"
    with zipfile.ZipFile(stopper[2]) as src, zipfile.ZipFile(nobin, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item))
    assert main(["fmu", "validate", str(wrong), str(me), str(nobin)]) == 1
    out = capsys.readouterr().out
    assert f"{wrong}: 1 problem(s)" in out and "returned no instance" in out
    assert f"{me}:" in out and "model exchange only" in out
    assert f"{nobin}:" in out and f"no binary for this platform ({fmpy.platform})" in out
    assert ": valid" not in out
