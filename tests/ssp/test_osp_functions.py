"""OSP-IS functions, variable groups, EndTime and --stop, each on a small system the
test writes over the shipped lag FMU (y' = (k u - y) / T), against libcosim
(libcosimpy's ``from_osp_config_file``) running the very same file."""

import shutil
from pathlib import Path

import numpy as np
import pytest

from cosim.cli import main
from cosim.errors import UserError
from cosim.observers import read_recording
from cosim.scenario import run_scenario
from libcosim_runs import run_libcosim
from ssp_testdata import line_of

ROOT = Path(__file__).resolve().parents[2]
LAG = ROOT / "fmus" / "build" / "lag.fmu"
VR_Y = 3
NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"

pytestmark = pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")

# lag's variable groups: a nested group around each of its two real signals
GROUPS = """<?xml version="1.0" encoding="utf-8"?>
<OspModelDescription xmlns="http://opensimulationplatform.com/MSMI/OSPModelDescription" version="0.1">
  <UnitDefinitions><Unit name="one"><BaseUnit factor="1.0" offset="0.0"/></Unit></UnitDefinitions>
  <VariableGroups>
    <Generic name="out_port"><Generic name="out_value"><Variable ref="y"/></Generic></Generic>
    <Generic name="in_port"><Generic name="in_value"><Variable ref="u"/></Generic></Generic>
    <Generic name="out"><Variable ref="y"/></Generic>
    <Generic name="in"><Variable ref="u"/></Generic>
    <Generic name="both"><Variable ref="u"/><Variable ref="y"/></Generic>
  </VariableGroups>
</OspModelDescription>
"""


def _sim(name, **initial):
    values = "".join(f'<InitialValue variable="{k}"><Real value="{v}"/></InitialValue>'
                     for k, v in initial.items())
    return f'    <Simulator name="{name}" source="lag.fmu"><InitialValues>{values}</InitialValues></Simulator>\n'


def _var(sim, name):
    return f'<Variable simulator="{sim}" name="{name}"/>'


def _system(folder: Path, simulators: str, connections: str, functions: str = "",
            end: str = "<EndTime>0.5</EndTime>") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(LAG, folder / "lag.fmu")
    (folder / "lag_OspModelDescription.xml").write_text(GROUPS)
    path = folder / "OspSystemStructure.xml"
    path.write_text(f"""<?xml version="1.0" encoding="utf-8"?>
<OspSystemStructure xmlns="{NS}" version="0.1">
  <StartTime>0.0</StartTime>
  {end}
  <BaseStepSize>0.001</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
{simulators}  </Simulators>
  {f"<Functions>{functions}</Functions>" if functions else ""}
  <Connections>
{connections}  </Connections>
</OspSystemStructure>
""")
    return path


def _cosim(path, out, *extra):
    assert main(["run", str(path), "-o", str(out), "--no-plot", *extra]) == 0
    return read_recording(out)


FUNCTIONS = """
    <LinearTransformation name="scale" factor="2.0" offset="0.5"/>
    <Sum name="total" inputCount="2"/>
    <VectorSum name="vtotal" inputCount="2" dimension="1"/>"""

FUNCTION_CONNECTIONS = f"""
    <SignalConnection>{_var("a", "y")}<Signal function="scale" name="in"/></SignalConnection>
    <SignalConnection><Signal function="scale" name="out"/>{_var("d", "u")}</SignalConnection>
    <SignalConnection>{_var("a", "y")}<Signal function="total" name="in[0]"/></SignalConnection>
    <SignalConnection>{_var("b", "y")}<Signal function="total" name="in[1]"/></SignalConnection>
    <SignalConnection><Signal function="total" name="out"/>{_var("c", "u")}</SignalConnection>
    <SignalGroupConnection><VariableGroup simulator="a" name="out"/><SignalGroup function="vtotal" name="in[0]"/></SignalGroupConnection>
    <SignalGroupConnection><VariableGroup simulator="b" name="out"/><SignalGroup function="vtotal" name="in[1]"/></SignalGroupConnection>
    <SignalGroupConnection><SignalGroup function="vtotal" name="out"/><VariableGroup simulator="e" name="in"/></SignalGroupConnection>
"""


@pytest.fixture
def functions_system(tmp_path):
    sims = (_sim("a", u=1.0, T=0.1) + _sim("b", u=2.0, T=0.2) + _sim("c", T=0.05)
            + _sim("d", T=0.05) + _sim("e", T=0.05))
    return _system(tmp_path / "functions", sims, FUNCTION_CONNECTIONS, FUNCTIONS)


def test_functions_match_libcosim_and_the_analytic_signals(functions_system, tmp_path):
    """Sum and VectorSum feed a.y + b.y to c and e, LinearTransformation 2 a.y + 0.5 to
    d, in the exchange after each step (no extra delay); EndTime 0.5 s ends the run."""
    names = ["a", "b", "c", "d", "e"]
    ref = run_libcosim("osp", functions_system.parent, [(n, VR_Y) for n in names], steps=500)
    rec = _cosim(functions_system, tmp_path / "out")
    assert rec["time"].iloc[-1] == 0.5 and len(rec) == 501
    got = rec[[f"{n}.y" for n in names]].to_numpy()[1:]
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14)
    # independent of libcosim: a, b are exact first-order steps; the sums are their sum
    t = rec["time"].to_numpy()
    np.testing.assert_allclose(rec["a.y"], 1 - np.exp(-t / 0.1), atol=1e-12)
    np.testing.assert_allclose(rec["b.y"], 2 * (1 - np.exp(-t / 0.2)), atol=1e-12)
    # a row holds the outputs after the step to its time and the sums the simulators
    # stepped with, computed from the row before
    np.testing.assert_array_equal(rec["total.y"][1:], (rec["a.y"] + rec["b.y"])[:-1])
    np.testing.assert_array_equal(rec["vtotal.y0"], rec["total.y"])
    np.testing.assert_array_equal(rec["c.y"], rec["e.y"])
    # c and d: exact lags (T = 0.05 s) of a + b and of 2 a + 0.5 held over each step
    phi = np.exp(-0.001 / 0.05)
    for lag, u in (("c.y", rec["a.y"] + rec["b.y"]), ("d.y", 2 * rec["a.y"] + 0.5)):
        want = [0.0]
        for un in u.to_numpy()[:-1]:
            want.append(phi * want[-1] + (1 - phi) * un)
        np.testing.assert_allclose(rec[lag], want, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("old, new, line_text, message", [
    ('<Sum name="total" inputCount="2"/>', '<Product name="total" inputCount="2"/>',
     "<Product", "unsupported element <ospis:Product>: function type"),
    ('function="total" name="in[1]"', 'function="total" name="in[2]"', 'name="in[2]"',
     "function 'total' (Sum) has no signal 'in[2]' (have: in[0], in[1], out)"),
    (f'{_var("b", "y")}<Signal function="total" name="in[1]"/>',
     f'{_var("b", "y")}<Signal function="total" name="in[0]"/>', 'b" name="y"/><Signal',
     "input 'total:in[0]' is connected twice"),
    ('<Signal function="total" name="out"/>', '<Signal function="totl" name="out"/>',
     'function="totl"', "no function 'totl'"),
    ('dimension="1"', 'dimension="2"', '<SignalGroup function="vtotal" name="in[0]"',
     "variable group 'a:out' has 1 variables, function 'vtotal' has dimension 2"),
])
def test_a_bad_function_is_located(functions_system, old, new, line_text, message):
    text = functions_system.read_text()
    assert old in text
    functions_system.write_text(text.replace(old, new, 1))
    with pytest.raises(UserError) as e:
        run_scenario(functions_system, None, plot=False)
    assert message in e.value.message
    assert e.value.where == f"{functions_system}:{line_of(functions_system, line_text)}"


def test_an_unconnected_function_signal_is_located_at_the_function(functions_system):
    text = functions_system.read_text()
    cut = f'    <SignalConnection>{_var("b", "y")}<Signal function="total" name="in[1]"/></SignalConnection>\n'
    functions_system.write_text(text.replace(cut, ""))
    with pytest.raises(UserError) as e:
        run_scenario(functions_system, None, plot=False)
    assert e.value.message == "function 'total': no connection to in[1]"
    assert e.value.where == f"{functions_system}:{line_of(functions_system, '<Sum')}"


BOND = """    <VariableGroupConnection>
      <VariableGroup simulator="b" name="in_port"/><VariableGroup simulator="a" name="out_port"/>
    </VariableGroupConnection>
    <VariableGroupConnection>
      <VariableGroup simulator="a" name="in"/><VariableGroup simulator="b" name="out"/>
    </VariableGroupConnection>
"""


def test_variable_group_connections_match_libcosim(tmp_path):
    """a.y -> b.u through nested groups, b.y -> a.u through flat ones, each written
    input side first: a loop of two lags (no feed-through), k = 0.5 and 1."""
    path = _system(tmp_path / "bond", _sim("a", k=0.5, T=0.1) + _sim("b", T=0.2), BOND,
                   end="")
    ref = run_libcosim("osp", path.parent, [("a", VR_Y), ("b", VR_Y)], steps=300)
    rec = _cosim(path, tmp_path / "out", "--stop", "0.3")
    assert rec["time"].iloc[-1] == 0.3
    np.testing.assert_allclose(rec[["a.y", "b.y"]].to_numpy()[1:], ref, rtol=1e-12,
                               atol=1e-14)


@pytest.mark.parametrize("old, new, message", [
    ('simulator="a" name="in"', 'simulator="a" name="both"',
     "variable groups 'a:both' and 'b:out' do not match: 2 and 1 variables"),
    ('simulator="b" name="in_port"', 'simulator="b" name="in"',
     "variable groups 'b:in' and 'a:out_port' do not match: 0 and 1 nested groups"),
    ('simulator="a" name="in"', 'simulator="a" name="inn"',
     "simulator 'a' has no variable group 'inn' (have: out_port, in_port, out, in, both)"),
])
def test_groups_that_do_not_match_are_located(tmp_path, old, new, message):
    path = _system(tmp_path / "bond", _sim("a") + _sim("b"), BOND.replace(old, new), end="")
    with pytest.raises(UserError) as e:
        run_scenario(path, None, plot=False, stop=0.1)
    assert message in e.value.message
    assert e.value.where.startswith(f"{path}:")


def test_a_group_needs_the_model_description_and_its_variables(tmp_path):
    path = _system(tmp_path / "bond", _sim("a") + _sim("b"), BOND, end="")
    md = path.parent / "lag_OspModelDescription.xml"
    md.write_text(GROUPS.replace('<Variable ref="u"/></Generic></Generic>',
                                 '<Variable ref="w"/></Generic></Generic>'))
    with pytest.raises(UserError) as e:
        run_scenario(path, None, plot=False, stop=0.1)
    assert e.value.message == "FMU 'lag.fmu' has no variable 'w'"
    line = line_of(md, 'ref="w"')
    assert e.value.where == f"{md}:{line}"
    md.unlink()
    with pytest.raises(UserError) as e:
        run_scenario(path, None, plot=False, stop=0.1)
    assert "simulator 'b' has no variable groups: no lag_OspModelDescription.xml" in e.value.message


def test_without_end_time_stop_comes_from_the_command_line(tmp_path, capsys):
    path = _system(tmp_path / "plain", _sim("a", u=1.0, T=0.1), "", end="")
    assert main(["run", str(path), "-o", str(tmp_path / "x"), "--no-plot"]) == 2
    assert capsys.readouterr().err == (
        f"error: {path}: an OspSystemStructure without <EndTime> has no stop time, or run it "
        "with --stop T\n")
    rec = _cosim(path, tmp_path / "y", "--stop", "0.2", "--step", "0.002")
    assert rec["time"].iloc[-1] == 0.2 and len(rec) == 101
    np.testing.assert_allclose(rec["a.y"], 1 - np.exp(-rec["time"] / 0.1), atol=1e-12)


def test_stop_and_step_options_are_for_system_files_only(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text("stop: 1\nbase_step: 0.001\ncomponents: {g: {type: gain}}\n")
    assert main(["run", str(f), "--stop", "2", "--no-plot"]) == 2
    assert capsys.readouterr().err.startswith("error: --stop: --stop and --step are for "
                                              "system files")


def test_ecco_runs_fixed_step_with_a_warning_and_a_step_is_rounded_down(tmp_path, caplog):
    path = _system(tmp_path / "ecco", _sim("a", u=1.0, T=0.1), "")
    text = path.read_text().replace("<Algorithm>fixedStep</Algorithm>", "<Algorithm>ecco</Algorithm>")
    text = text.replace('<Simulator name="a" source="lag.fmu">',
                        '<Simulator name="a" source="lag.fmu" stepSize="0.0025">')
    path.write_text(text.replace("</Connections>", "</Connections>\n  <EccoConfiguration>"
                                 "<StepSize>0.001</StepSize></EccoConfiguration>"))
    s = run_scenario(path, tmp_path / "out", plot=False)
    assert s["status"] == "completed"
    warned = [r.getMessage() for r in caplog.records if r.name == "cosim.osp"]
    assert f"{path}:{line_of(path, '<Algorithm>')}: algorithm ecco (adaptive step) is not " \
           "implemented: running fixed-step Jacobi at BaseStepSize 0.001 s" in warned
    assert any("stepSize 0.0025 s is not a multiple of BaseStepSize; it steps every 2 base "
               "steps (0.002 s)" in w for w in warned)
    y = np.unique(read_recording(tmp_path / "out")["a.y"].to_numpy())
    np.testing.assert_allclose(y, 1 - np.exp(-0.002 * np.arange(251) / 0.1), atol=1e-12)


def test_a_scenario_gives_the_stop_a_system_file_lacks(tmp_path):
    path = _system(tmp_path / "plain", _sim("a", u=1.0, T=0.1), "", end="")
    f = tmp_path / "s.yaml"
    f.write_text(f"name: s\nsystem: {path}\n")
    with pytest.raises(UserError) as e:
        run_scenario(f, None, plot=False)
    assert e.value.message == ("an OspSystemStructure without <EndTime> has no stop time, "
                               "or give 'stop:' in the scenario")
    f.write_text(f"name: s\nsystem: {path}\nstop: 0.1\n")
    s = run_scenario(f, tmp_path / "out", plot=False)
    assert s["status"] == "completed" and read_recording(tmp_path / "out")["time"].iloc[-1] == 0.1
