"""Every SSP file cosim writes, and the hand-written test systems, are valid against the
SSP 1.0 standard's own XML schemas (as FMPy ships them); ``cosim check`` reports a
violation at its file and line, inline parameter sets included."""

import shutil
import zipfile

import pytest
import yaml

from cosim.cli import main
from cosim.ssp_export import export_ssp
from cosim.ssp_schema import check_file
from ssp_testdata import DATA, ROOT, line_of





def test_the_exported_main_job_is_valid(case1_export):
    archive, _, _ = case1_export
    assert check_file(archive) == []


SWITCH = """
from cosim.component import Boolean, NativeComponent, Real


class Switch(NativeComponent):
    \"\"\"y = u if on else 0 (a user type with a Boolean parameter).\"\"\"
    type_name = "switch"
    variables = [Boolean("on", "parameter", True), Real("u", "input", 0.0),
                 Real("y", "output", 0.0)]

    def step(self, t, dt):
        self.y = self.u if self.on else 0.0
"""


def test_an_export_with_every_feature_cosim_writes_is_valid(tmp_path, monkeypatch):
    """Real, Integer, Boolean and String parameters (a user type ``module:Class``
    among the exported ones), a linear transformation, a description, the org.cosim
    master annotation and a component's step hint and sampling annotations."""
    (tmp_path / "ssp_switch.py").write_text(SWITCH)
    monkeypatch.syspath_prepend(str(tmp_path))
    sc = {"name": "all_features", "description": "a <described> & quoted \"system\"",
          "stop": 0.1, "base_step": 0.01, "algorithm": "gauss-seidel", "order": ["ring", "g"],
          "extrapolation": "linear",
          "components": {"ring": {"type": "force_ring", "parameters": {
                             "noise_std": 0.02, "seed": 3}},
                         "ctrl": {"type": "force_controller", "parameters": {
                             "kp": 7, "enable": True}},            # Real 1.0, as natively
                         "sw": {"type": "ssp_switch:Switch", "parameters": {"on": False}},
                         "w": {"fmu": str(ROOT / "fmus/build/motor_winch.fmu"),
                               "parameters": {"parameter_set": "datasheet"}},
                         "g": {"type": "gain", "parameters": {"k": -1e-300}},
                         "slow": {"type": "gain", "step": 0.05, "sampled": True,
                                  "computation_delay": "sample"}},
          "connections": [{"from": "ring.f_meas", "to": "g.u", "gain": 2.0, "offset": 0.5},
                          "g.y -> sw.u",
                          "ctrl.u -> w.u"]}
    f = tmp_path / "all.yaml"
    f.write_text(yaml.safe_dump(sc, sort_keys=False))
    export_ssp(f, tmp_path / "all.ssp")
    with zipfile.ZipFile(tmp_path / "all.ssp") as z:
        ssd = z.read("SystemStructure.ssd").decode()
    for text in ('<ssv:Integer value="3"/>', '<ssv:Boolean value="false"/>',
                 '<ssv:String value="datasheet"/>', '<ssv:Real value="7.0"/>',
                 '<ssv:Real value="1.0"/>',
                 '<ssv:Real value="-1e-300"/>', 'factor="2.0" offset="0.5"', "<cosim:Master",
                 '<osp:StepSizeHint value="0.05"/>', '<cosim:Component sampled="true"'):
        assert text in ssd
    assert check_file(tmp_path / "all.ssp") == []


def test_the_hand_written_test_systems_are_valid():
    assert check_file(DATA / "SystemStructure.ssd") == []
    assert check_file(DATA / "second.ssv") == []


@pytest.mark.parametrize("old, new, line_text, message", [
    ("<ssd:Connections>", "<ssd:Connections><ssd:Wire/>", "<ssd:Wire/>",
     "Element 'ssd:Wire': This element is not expected. Expected is ( ssd:Connection )."),
    ('<ssv:Real value="0.1"/>', '<ssv:Real value="0.1" unit="s" scale="2"/>', 'scale="2"',
     "Element 'ssv:Real', attribute 'scale': The attribute 'scale' is not allowed."),
    ('kind="output"', 'kind="outlet"', 'kind="outlet"', "Element 'ssd:Connector', attribute "
     "'kind': [facet 'enumeration'] The value 'outlet' is not an element of the set"),
    ('factor="2.0"', 'factor="two"', 'factor="two"',
     "'two' is not a valid value of the atomic type 'xs:double'"),
])
def test_a_violation_is_reported_at_its_line(tmp_path, old, new, line_text, message):
    ssd = tmp_path / "SystemStructure.ssd"
    text = (DATA / "SystemStructure.ssd").read_text()
    assert old in text
    ssd.write_text(text.replace(old, new, 1))
    problems = check_file(ssd)
    assert len(problems) == 1, problems
    assert problems[0][0] == f"{ssd}:{line_of(ssd, line_text)}"
    assert message in problems[0][1]


def test_an_archive_member_is_located_in_the_archive(tmp_path):
    d = tmp_path / "sys"
    shutil.copytree(DATA, d)
    ssv = d / "second.ssv"
    ssv.write_text(ssv.read_text().replace('<ssv:Parameter name="k">', "<ssv:Parameter>"))
    archive = tmp_path / "sys.ssp"
    with zipfile.ZipFile(archive, "w") as z:
        for f in sorted(d.iterdir()):
            z.write(f, f.name)
    assert check_file(archive) == [
        (f"{archive}!second.ssv:{line_of(ssv, '<ssv:Parameter>')}",
         "Element 'ssv:Parameter': The attribute 'name' is required but missing.")]


def test_cli_check_exit_codes(tmp_path, capsys):
    assert main(["check", str(DATA / "SystemStructure.ssd"), str(DATA / "second.ssv")]) == 0
    assert "valid (SSP 1.0 schema)" in capsys.readouterr().err
    bad = tmp_path / "bad.ssd"
    bad.write_text((DATA / "SystemStructure.ssd").read_text().replace("</ssd:System>",
                                                                       "</ssd:Sys>"))
    assert main(["check", str(bad)]) == 1
    out = capsys.readouterr()
    assert out.out.startswith(f"{bad}:{line_of(bad, '</ssd:Sys>')}: not well-formed XML")
    other = tmp_path / "other.ssd"
    other.write_text('<?xml version="1.0"?>\n<model xmlns="urn:x"/>\n')
    assert main(["check", str(other)]) == 1
    assert f"{other}:2: root element <model> in namespace 'urn:x' is not an SSP 1.0 file" \
        in capsys.readouterr().out
    assert main(["check", str(tmp_path / "none.ssd")]) == 2
    assert "does not exist" in capsys.readouterr().err
    (tmp_path / "x.txt").write_text("")
    assert main(["check", str(tmp_path / "x.txt")]) == 2
