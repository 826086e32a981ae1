"""SSP system files run as scenarios, against libcosim (libcosimpy) loading the very
same SystemStructure.ssd: two shipped C lag FMUs, the second fed through a linear
transformation (factor 2, offset 0.5), start values and parameters from an inline
parameter set and from an .ssv file, the step from the OSP annotation."""

import zipfile

import numpy as np
import pytest

from cosim.cli import main
from libcosim_runs import run_libcosim
from cosim.errors import UserError
from cosim.observers import read_recording
from cosim.scenario import run_scenario
from cosim.ssp import scenario_data
from cosim.ssp_export import export_ssp
from ssp_testdata import LAG, ROOT, edit, line_of

WATCH = [("first", "y"), ("second", "u"), ("second", "y")]
VR = {"k": 0, "T": 1, "u": 2, "y": 3}          # lag.fmu's value references

pytestmark = pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")






def _run(path, out):
    s = run_scenario(path, out, plot=False)
    assert s["status"] == "completed", s["error"]
    return read_recording(out)


def test_ssd_matches_libcosim_running_the_same_file(system, tmp_path):
    ref = run_libcosim("ssp", system.parent, [(c, VR[v]) for c, v in WATCH])
    rec = _run(system, tmp_path / "out")
    got = rec[["first.y", "second.y"]].to_numpy()[1:]    # row 0 is t = 0 (outputs recorded)
    assert ref.shape == (1000, 3) and got.shape == (1000, 2)
    assert rec["time"].iloc[-1] == 1.0
    # the oracle's system really exercises the file: T = 0.1 s from the inline set,
    # the transformation, k = 3 from the .ssv file
    assert ref[-1, 0] == pytest.approx(1 - np.exp(-10), abs=1e-3)
    assert ref[-1, 1] == pytest.approx(2 * ref[-1, 0] + 0.5, abs=1e-3)
    np.testing.assert_allclose(got, ref[:, [0, 2]], rtol=1e-12, atol=1e-14)


def test_ssp_archive_gives_the_same_recording_as_its_ssd(system, tmp_path):
    archive = tmp_path / "two_lags.ssp"
    with zipfile.ZipFile(archive, "w") as z:
        for f in system.parent.iterdir():
            z.write(f, f.name)
    a = _run(archive, tmp_path / "ssp")
    b = _run(system, tmp_path / "ssd")
    assert list(a.columns) == list(b.columns) and (a.to_numpy() == b.to_numpy()).all()


def test_cli_runs_an_ssd(system, tmp_path, capsys):
    assert main(["run", str(system), "-o", str(tmp_path / "cli"), "--no-plot"]) == 0
    assert "two_lags" in capsys.readouterr().out


@pytest.mark.parametrize("old, new, line_text, message", [
    ('<ssc:LinearTransformation factor="2.0" offset="0.5"/>',
     '<ssc:BooleanMappingTransformation/>', "BooleanMappingTransformation",
     "unsupported element <ssc:BooleanMappingTransformation>: in <ssd:Connection>"),
    ('<ssd:Connections>', '<ssd:SignalDictionaries/><ssd:Connections>', "SignalDictionaries",
     "unsupported element <ssd:SignalDictionaries>: in <ssd:System>"),
    ('<ssc:Annotation type="com.opensimulationplatform">',
     '<ssc:Annotation type="org.example.tool">', "org.example.tool",
     "annotation type 'org.example.tool'"),
    ('<ssv:Parameter name="T">', '<ssv:Parameter name="tau">', 'name="tau"',
     "parameter 'tau': FMU 'lag.fmu' has no such variable"),
    ('endConnector="u"', 'endConnector="uu"', 'endConnector="uu"',
     "component 'second' has no variable 'uu'"),
    ('<ssd:ParameterBinding source="second.ssv"/>',
     '<ssd:ParameterBinding source="second.ssv" priority="2"/>', 'priority=',
     "unsupported SSP attribute 'priority'"),
    ('baseStepSize="0.001"', 'baseStepSize="fast"', 'baseStepSize',
     "baseStepSize='fast' is not a number"),
])
def test_an_unsupported_or_bad_element_is_named_with_file_and_line(system, old, new,
                                                                     line_text, message):
    edit(system, (old, new))
    with pytest.raises(UserError) as e:
        run_scenario(system, None, plot=False)
    assert e.value.where == f"{system}:{line_of(system, line_text)}"
    assert message in e.value.message


def test_a_bad_parameter_file_is_located_in_it(system):
    ssv = system.parent / "second.ssv"
    edit(ssv, ('<ssv:Real value="3.0"/>', '<ssv:Real value="three"/>'))
    with pytest.raises(UserError) as e:
        scenario_data(system)
    assert e.value.where == f"{ssv}:{line_of(ssv, 'three')}"
    assert "'three' is not a valid Real" in e.value.message


def test_broken_xml_and_a_missing_step_exit_2_on_the_cli(system, tmp_path, capsys):
    text = system.read_text()
    system.write_text(text.replace("</ssd:System>", "</ssd:Sys>"))
    assert main(["run", str(system), "-o", str(tmp_path / "x"), "--no-plot"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {system}:{line_of(system, '</ssd:Sys>')}: not well-formed XML")
    start = text.index("    <ssd:Annotations>")
    end = text.index("</ssd:Annotations>") + len("</ssd:Annotations>")
    system.write_text(text[:start] + text[end:])
    assert main(["run", str(system), "-o", str(tmp_path / "x"), "--no-plot"]) == 2
    assert "no step size" in capsys.readouterr().err


def _scenario(system, tmp_path, extra):
    import yaml
    f = tmp_path / "with_system.yaml"
    f.write_text(yaml.safe_dump({"name": "with_system", "system": str(system), **extra},
                                sort_keys=False))
    return f


def test_a_system_entry_in_a_scenario_adds_events_components_and_expectations(system, tmp_path):
    """The YAML's own stop, an event on the system's input and a YAML component fed
    by the system; until the event the run is the plain .ssd run."""
    plain = _run(system, tmp_path / "plain")
    f = _scenario(system, tmp_path, {
        "stop": 0.5,
        "components": {"twice": {"type": "gain", "parameters": {"k": 2.0}}},
        "connections": ["second.y -> twice.u"],
        "events": [{"at": 0.2, "target": "first.u", "set": 0.0}],
        "expect": [{"name": "decays after the event", "metric": "max_error",
                    "signal": "first.y", "reference": 0.0, "window": [0.45, 0.5],
                    "max": float(np.exp(-2.5) + 1e-3)}]})
    s = run_scenario(f, tmp_path / "yaml", plot=False)
    assert s["status"] == "completed" and s["exit_code"] == 0, s
    rec = read_recording(tmp_path / "yaml")
    assert rec["time"].iloc[-1] == 0.5
    before = rec["time"] <= 0.2
    assert (rec.loc[before, ["first.y", "second.y"]].to_numpy()
            == plain.loc[plain["time"] <= 0.2, ["first.y", "second.y"]].to_numpy()).all()
    np.testing.assert_array_equal(rec["twice.y"].to_numpy()[1:], 2 * rec["second.y"].to_numpy()[:-1])


def test_a_system_component_name_taken_by_the_yaml_is_located(system, tmp_path):
    f = _scenario(system, tmp_path, {"components": {"first": {"type": "gain"}}})
    with pytest.raises(UserError) as e:
        run_scenario(f, None, plot=False)
    assert "component 'first' is already in the system" in e.value.message
    assert e.value.where.startswith(f"{f}:{line_of(f, 'first:')}")


RIG = {"name": "winch_vessel", "start": 0.0, "stop": 0.5, "base_step": 0.001,
       "algorithm": "gauss-seidel", "order": ["winch", "vessel"],
       "components": {"winch": {"fmu": str(ROOT / "fmus/build/motor_winch.fmu"),
                                "parameters": {"parameter_set": "datasheet", "u": 0.2}},
                      "vessel": {"fmu": str(ROOT / "fmus/build/heave_vessel.fmu"),
                                 "parameters": {"m": 0.0, "k1": 50.0, "z_osc": 0.5}}},
       "connections": ["winch.l_w -> vessel.l_w", "winch.v_w -> vessel.v_w",
                       {"from": "vessel.T", "to": "winch.T", "gain": 1.0, "offset": 0.0}],
       "events": [{"at": 0.25, "target": "winch.u", "set": -0.1}],
       "record": {"format": "csv"}}


def test_export_ssp_round_trip_gives_the_same_recording(tmp_path, capsys):
    """A winch-vessel scenario (Gauss-Seidel, an order, an event) exported to SSP and
    run back through ``system:`` with the same event gives the same bits."""
    import yaml
    orig = tmp_path / "rig.yaml"
    orig.write_text(yaml.safe_dump(RIG, sort_keys=False))
    archive = tmp_path / "rig.ssp"
    assert main(["export", "ssp", str(orig), "-o", str(archive)]) == 0
    assert f"note: {orig}:{line_of(orig, 'events:')}: events: has no SSP form" \
        in capsys.readouterr().err
    with zipfile.ZipFile(archive) as z:
        assert sorted(z.namelist()) == ["SystemStructure.ssd", "resources/heave_vessel.fmu",
                                        "resources/motor_winch.fmu"]
    back = tmp_path / "back.yaml"
    back.write_text(yaml.safe_dump({"name": "back", "system": str(archive),
                                    "events": RIG["events"], "record": RIG["record"]}))
    a = _run(orig, tmp_path / "a")
    b = _run(back, tmp_path / "b")
    assert list(a.columns) == list(b.columns) and len(a) == 501
    assert (a.to_numpy() == b.to_numpy()).all()
    assert a["vessel.T"].std() > 0.01                                # it does something


def test_libcosim_runs_an_exported_archive_as_cosim_runs_it_with_jacobi(tmp_path):
    """The export is an SSP other tools load: libcosim (fixed step, i.e. Jacobi) gives
    the bits-close recording of cosim running the Jacobi variant of the scenario."""
    import yaml
    sc = {k: v for k, v in RIG.items() if k not in ("events", "order")}
    sc["algorithm"] = "jacobi"
    f = tmp_path / "jacobi.yaml"
    f.write_text(yaml.safe_dump(sc, sort_keys=False))
    export_ssp(f, tmp_path / "rig.ssp")
    with zipfile.ZipFile(tmp_path / "rig.ssp") as z:
        z.extractall(tmp_path / "unpacked")
    from fmpy import read_model_description
    vr = {v.name: v.valueReference for v in read_model_description(
        str(ROOT / "fmus/build/heave_vessel.fmu")).modelVariables}
    ref = run_libcosim("ssp", tmp_path / "unpacked", [("vessel", vr["T"]), ("vessel", vr["x"])],
                       steps=500)
    got = _run(f, tmp_path / "cosim")[["vessel.T", "vessel.x"]].to_numpy()[1:]
    assert np.ptp(ref[:, 0]) > 0.01
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12)


def test_an_ssd_without_stop_or_step_runs_with_stop_and_step_options(system, tmp_path, capsys):
    """libcosim's own SSP test systems give no stopTime (and some no step): --stop and
    --step supply them; without them the error stays located at the file."""
    full = _run(system, tmp_path / "full")
    edit(system, ('stopTime="1.0"', ""))
    out = tmp_path / "half"
    assert main(["run", str(system), "-o", str(out), "--no-plot"]) == 2
    assert capsys.readouterr().err == (f"error: {system}:2: give <ssd:DefaultExperiment "
                                       "stopTime=...> (s), or run it with --stop T\n")
    assert main(["run", str(system), "-o", str(out), "--no-plot", "--stop", "0.5"]) == 0
    half = read_recording(out)
    assert half["time"].iloc[-1] == 0.5
    assert (half.to_numpy() == full.to_numpy()[:501]).all()
    text = system.read_text()
    start = text.index("    <ssd:Annotations>")
    end = text.index("</ssd:Annotations>") + len("</ssd:Annotations>")
    system.write_text(text[:start] + text[end:])
    assert main(["run", str(system), "-o", str(out), "--no-plot", "--stop", "0.5"]) == 2
    assert "no step size" in capsys.readouterr().err
    assert main(["run", str(system), "-o", str(tmp_path / "step"), "--no-plot", "--stop",
                 "0.5", "--step", "0.001"]) == 0
    assert (read_recording(tmp_path / "step").to_numpy() == half.to_numpy()).all()
