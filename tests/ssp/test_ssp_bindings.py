"""Parameter bindings on systems (SSP 1.0): hierarchical names ``element.variable``
(``system.element.variable`` into nested systems), a binding's ``prefix`` prepended
to its names, later bindings over earlier ones, higher levels over lower ones.
Oracles: the same values bound on the components give the same bits; FMPy's runner,
whose one parameter set takes exactly such hierarchical names, in test_fmpy_peer.py."""

import pytest

from cosim.errors import UserError
from cosim.observers import read_recording
from cosim.scenario import run_scenario
from cosim.ssp import scenario_data
from cosim.ssp_schema import check_file
from ssp_testdata import LAG, NESTED, edit, line_of, with_lag

pytestmark = pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")
ON_SECOND = """        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="second.ssv"/>
        </ssd:ParameterBindings>
"""


def _set(name: str, values: dict) -> str:
    params = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v}"/></ssv:Parameter>'
                     for k, v in values.items())
    return (f'<ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" '
            f'name="{name}"><ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet>'
            "</ssd:ParameterValues></ssd:ParameterBinding>")


def _on_system(ssd, system: str, *bindings: str):
    """``bindings`` on system ``system``, before its elements (the schema's order)."""
    text = ssd.read_text()
    at = text.index("<ssd:Elements>", text.index(f'<ssd:System name="{system}">'))
    ssd.write_text(text[:at] + f'<ssd:ParameterBindings>{"".join(bindings)}'
                   "</ssd:ParameterBindings>\n" + text[at:])
    assert check_file(ssd) == []
    return ssd


def _run(path, out):
    s = run_scenario(path, out, plot=False)
    assert s["status"] == "completed", s["error"]
    return read_recording(out)


def test_a_prefixed_system_binding_is_the_component_binding(system, tmp_path):
    plain = _run(system, tmp_path / "plain")
    edit(system, (ON_SECOND, ""))
    _on_system(system, "lags", '<ssd:ParameterBinding source="second.ssv" prefix="second."/>')
    assert scenario_data(system)["components"]["second"]["parameters"] == {"k": 3.0, "T": 0.2}
    rec = _run(system, tmp_path / "system")
    assert (rec.to_numpy() == plain.to_numpy()).all()


def test_system_bindings_override_component_ones_and_later_earlier_ones(system):
    _on_system(system, "lags", _set("a", {"first.T": 0.3, "second.k": 4.0}),
               _set("b", {"second.k": 5.0}))
    comps = scenario_data(system)["components"]
    assert comps["first"]["parameters"] == {"u": 1.0, "T": 0.3}      # over the inline 0.1
    assert comps["second"]["parameters"] == {"k": 5.0, "T": 0.2}     # b after a, over .ssv


def test_nested_bindings_take_hierarchical_names_the_top_level_winning(tmp_path):
    ssd = with_lag(NESTED, tmp_path) / "SystemStructure.ssd"
    _on_system(ssd, "pair", _set("inner", {"first.T": 0.4, "second.k": 4.0}))
    _on_system(ssd, "top", _set("outer", {"pair.second.k": 5.0, "third.u": 0.25}))
    comps = scenario_data(ssd)["components"]
    assert comps["pair__first"]["parameters"] == {"T": 0.4}
    assert comps["pair__second"]["parameters"] == {"k": 5.0, "T": 0.2}
    assert comps["third"]["parameters"] == {"T": 0.05, "u": 0.25}


def test_a_name_that_matches_no_variable_is_located(system):
    _on_system(system, "lags", _set("a", {"first.tau": 0.3}))
    with pytest.raises(UserError) as e:
        scenario_data(system)
    assert "parameter 'first.tau': no component variable of that hierarchical name" \
        in e.value.message
    assert e.value.where == f"{system}:{line_of(system, 'first.tau')}"
