"""Nested SSP systems (``ssd:System`` in a system's elements, with its own input and
output connectors): flattened into components ``system__component`` and direct
connections, transformations along the way kept. Oracle: the same system written
flat by hand as a scenario gives the same bits (FMPy's runner, which reads nested
systems itself, is the peer in test_fmpy_peer.py)."""


import pytest
import yaml

from cosim.errors import UserError
from cosim.observers import read_recording
from cosim.scenario import run_scenario
from cosim.ssp import scenario_data
from cosim.ssp_schema import check_file
from ssp_testdata import LAG, NESTED, edit, line_of, with_lag

pytestmark = pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")


@pytest.fixture
def nested(tmp_path):
    return with_lag(NESTED, tmp_path) / "SystemStructure.ssd"






def test_the_nested_file_is_valid_ssp():
    assert check_file(NESTED / "SystemStructure.ssd") == []


def test_a_nested_system_is_read_as_flat_components_and_connections(nested):
    data = scenario_data(nested)
    assert list(data["components"]) == ["drive", "pair__first", "pair__second", "third"]
    assert data["components"]["pair__second"]["parameters"] == {"k": 3.0, "T": 0.2}
    assert sorted(data["connections"], key=str) == sorted([
        {"from": "drive.y", "to": "pair__first.u"},
        {"from": "pair__first.y", "to": "pair__second.u", "gain": 2.0, "offset": 0.5},
        {"from": "pair__second.y", "to": "third.u"}], key=str)


def test_a_nested_system_runs_as_its_flat_equivalent_written_by_hand(nested, tmp_path):
    lag = str(nested.parent / "lag.fmu")
    flat = {"name": "flat", "stop": 1.0, "base_step": 0.001, "algorithm": "jacobi",
            "components": {
                "drive": {"fmu": lag, "parameters": {"u": 1.0, "T": 0.02}},
                "pair__first": {"fmu": lag, "parameters": {"T": 0.1}},
                "pair__second": {"fmu": lag, "parameters": {"k": 3.0, "T": 0.2}},
                "third": {"fmu": lag, "parameters": {"T": 0.05}}},
            "connections": ["drive.y -> pair__first.u",
                            {"from": "pair__first.y", "to": "pair__second.u", "gain": 2.0,
                             "offset": 0.5},
                            "pair__second.y -> third.u"]}
    f = tmp_path / "flat.yaml"
    f.write_text(yaml.safe_dump(flat, sort_keys=False))
    for path, out in ((nested, "nested"), (f, "flat")):
        s = run_scenario(path, tmp_path / out, plot=False)
        assert s["status"] == "completed", s["error"]
    a, b = read_recording(tmp_path / "nested"), read_recording(tmp_path / "flat")
    cols = ["time", "drive.y", "pair__first.y", "pair__second.y", "third.y"]
    assert (a[cols].to_numpy() == b[cols].to_numpy()).all()
    assert a["third.y"].iloc[-1] == pytest.approx(3.0 * (2.0 * 1.0 + 0.5), abs=0.2)


@pytest.mark.parametrize("old, new, line_text, message", [
    ('startElement="pair" startConnector="out"', 'startElement="pair" startConnector="outt"',
     'startConnector="outt"', "system 'pair' has no connector 'outt'"),
    ('<ssd:Connector name="in" kind="input">\n            <ssc:Real/>',
     '<ssd:Connector name="in" kind="input">\n            <ssc:Real unit="m"/>',
     'unit="m"', "unsupported element <ssc:Real>: a unit on a system connector"),
    ('<ssd:Connection startElement="drive" startConnector="y" endElement="pair" '
     'endConnector="in"/>', '<ssd:Connection startElement="drive" startConnector="y" '
     'endConnector="in"/>', 'endConnector="in"/>',
     "a connection to the top system's own connectors"),
])
def test_bad_nesting_is_located(nested, old, new, line_text, message):
    edit(nested, (old, new))
    with pytest.raises(UserError) as e:
        scenario_data(nested)
    assert message in e.value.message
    assert e.value.where == f"{nested}:{line_of(nested, line_text)}"


def test_a_system_output_nobody_reads_connects_nothing(nested):
    edit(nested, ('<ssd:Connection startElement="pair" startConnector="out" endElement="third" '
                  'endConnector="u"/>', ""))
    assert [c["to"] for c in scenario_data(nested)["connections"]] == [
        "pair__second.u", "pair__first.u"]
