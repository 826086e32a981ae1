"""SSP units: ``ssd:Units`` definitions (``SI = factor * value + offset``), connector
units converted on a connection before its linear transformation (SSP 1.0), unless
``suppressUnitConversion``; parameter values given in a unit converted to the FMU
variable's unit. Oracles: the conversions by hand (km/h = m/s / 3.6, degC = K - 273.15)
and the plain system (T = 100 ms is T = 0.1 s)."""

from pathlib import Path

import numpy as np
import pytest

from ssp_testdata import LAG, edit, line_of
from cosim.errors import UserError
from cosim.observers import read_recording
from cosim.scenario import run_scenario
from cosim.ssp import scenario_data
from cosim.ssp_schema import check_file

pytestmark = pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")

UNITS = """  <ssd:Units>
    <ssc:Unit name="km/h"><ssc:BaseUnit m="1" s="-1" factor="0.2777777777777778"/></ssc:Unit>
    <ssc:Unit name="m/s"><ssc:BaseUnit m="1" s="-1"/></ssc:Unit>
    <ssc:Unit name="degC"><ssc:BaseUnit K="1" offset="273.15"/></ssc:Unit>
    <ssc:Unit name="K"><ssc:BaseUnit K="1"/></ssc:Unit>
    <ssc:Unit name="s"><ssc:BaseUnit s="1"/></ssc:Unit>
  </ssd:Units>
  <ssd:DefaultExperiment"""
Y = '<ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>'
U = '<ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>'




def _with_units(ssd: Path, first_y: str, second_u: str, *more) -> Path:
    text = ssd.read_text()
    first, second = text.index('name="first"'), text.index('name="second"')
    y_at = text.index(Y, first)
    u_at = text.index(U, second)
    text = (text[:y_at] + Y.replace("<ssc:Real/>", f'<ssc:Real unit="{first_y}"/>')
            + text[y_at + len(Y):u_at] + U.replace("<ssc:Real/>", f'<ssc:Real unit="{second_u}"/>')
            + text[u_at + len(U):])
    ssd.write_text(text.replace("  <ssd:DefaultExperiment", UNITS, 1))
    return edit(ssd, *more) if more else ssd




def _run(ssd, out):
    """The system run from a scenario recording the input second.u too."""
    import yaml
    f = out.parent / f"{out.name}.yaml"
    f.write_text(yaml.safe_dump({"system": str(ssd), "record": {
        "variables": ["first.y", "second.u", "second.y"]}}))
    s = run_scenario(f, out, plot=False)
    assert s["status"] == "completed", s["error"]
    return read_recording(out)


def _second_u(rec) -> tuple[np.ndarray, np.ndarray]:
    """(first.y, second.u set from it): Jacobi, the input recorded at t_k is the one
    the step from t_k used, set from the output at t_(k-1)."""
    return rec["first.y"].to_numpy()[:-1], rec["second.u"].to_numpy()[1:]


def test_connector_units_are_converted_before_the_transformation(system, tmp_path):
    plain = _run(system, tmp_path / "plain")
    y0, u0 = _second_u(plain)
    np.testing.assert_allclose(u0, 2.0 * y0 + 0.5, rtol=1e-15)       # the transformation
    _with_units(system, "km/h", "m/s")
    assert check_file(system) == []
    spec = scenario_data(system)["connections"][0]
    assert spec["gain"] == pytest.approx(2.0 / 3.6, rel=1e-15) and spec["offset"] == 0.5
    y, u = _second_u(_run(system, tmp_path / "kmh"))
    assert np.ptp(y) > 0.5
    np.testing.assert_allclose(u, 2.0 * (y / 3.6) + 0.5, rtol=1e-15)


def test_an_offset_unit_converts_with_its_offset(system, tmp_path):
    _with_units(system, "degC", "K")
    y, u = _second_u(_run(system, tmp_path / "degc"))
    np.testing.assert_allclose(u, 2.0 * (y + 273.15) + 0.5, rtol=1e-15)


def test_suppress_unit_conversion_keeps_only_the_transformation(system, tmp_path):
    _with_units(system, "km/h", "m/s", ('endConnector="u">',
                                        'endConnector="u" suppressUnitConversion="true">'))
    assert check_file(system) == []
    y, u = _second_u(_run(system, tmp_path / "suppressed"))
    np.testing.assert_allclose(u, 2.0 * y + 0.5, rtol=1e-15)


def test_a_parameter_in_a_unit_is_converted_to_the_fmu_unit(system, tmp_path):
    """first's T = 100 ms (a unit of the parameter set's own ssv:Units) is the plain
    system's T = 0.1 s: the same bits."""
    plain = _run(system, tmp_path / "plain")
    edit(system, ('<ssv:Parameter name="T"><ssv:Real value="0.1"/>',
                   '<ssv:Parameter name="T"><ssv:Real value="100" unit="ms"/>'),
          ("</ssv:Parameters>\n              </ssv:ParameterSet>",
           '</ssv:Parameters>\n                <ssv:Units><ssc:Unit name="ms"><ssc:BaseUnit s="1" '
           'factor="0.001"/></ssc:Unit></ssv:Units>\n              </ssv:ParameterSet>'))
    assert check_file(system) == []
    assert scenario_data(system)["components"]["first"]["parameters"]["T"] == 0.1
    rec = _run(system, tmp_path / "ms")
    assert (rec.to_numpy() == plain.to_numpy()).all()


@pytest.mark.parametrize("first_y, second_u, ssv_edit, line_text, message", [
    ("km/h", "furlong", None, 'unit="furlong"',
     "unit 'furlong' is not defined in the file's <Units>"),
    ("km/h", "K", None, '<ssd:Connection ', "unit 'km/h' cannot be converted to 'K' "
     "(other dimensions)"),
    ("km/h", "m/s", ('<ssv:Parameter name="k"><ssv:Real value="3.0"/>',
                     '<ssv:Parameter name="k"><ssv:Real value="3.0" unit="s"/>'),
     'unit="s"', "parameter 'k' is given in 's' but the FMU variable has no unit"),
])
def test_bad_units_are_located(system, first_y, second_u, ssv_edit, line_text, message):
    if ssv_edit:    # k is in second.ssv: define the unit there
        ssv = system.parent / "second.ssv"
        edit(ssv, ssv_edit, ("</ssv:Parameters>", '</ssv:Parameters><ssv:Units><ssc:Unit name="s">'
                          '<ssc:BaseUnit s="1"/></ssc:Unit></ssv:Units>'),
              ('xmlns:ssv=', 'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
                             'xmlns:ssv='))
        assert check_file(ssv) == []
        where = f"{ssv}:{line_of(ssv, line_text)}"
    _with_units(system, first_y, second_u)
    if not ssv_edit:
        where = f"{system}:{line_of(system, line_text)}"
    with pytest.raises(UserError) as e:
        scenario_data(system)
    assert e.value.where == where and message in e.value.message


def test_a_connector_unit_other_than_the_fmu_variable_unit_is_located(system):
    """lag's T is in s: a connector on it in K contradicts the FMU."""
    _with_units(system, "km/h", "m/s", (U, U + '<ssd:Connector name="T" kind="parameter">'
                                        '<ssc:Real unit="K"/></ssd:Connector>'))
    with pytest.raises(UserError) as e:
        scenario_data(system)
    assert "connector unit 'K' is not the unit of FMU variable 'T' ('s')" in e.value.message
    assert e.value.where == f"{system}:{line_of(system, '<ssc:Real unit=' + chr(34) + 'K')}"
