"""OspSystemStructure.xml run from a scenario (``system:``; the format has no stop
time), against libcosim's ``from_osp_config_file`` on the same file."""


import numpy as np
import pytest
import yaml

from cosim.errors import UserError
from libcosim_runs import run_libcosim
from cosim.observers import read_recording
from cosim.scenario import run_scenario
from ssp_testdata import LAG, OSP, with_lag

VR_Y = 3

pytestmark = pytest.mark.skipif(not LAG.exists(), reason="run tools/build_fmus.py first")


@pytest.fixture
def osp(tmp_path):
    return with_lag(OSP, tmp_path) / "OspSystemStructure.xml"


def _scenario(osp, tmp_path, **extra):
    f = tmp_path / "osp.yaml"
    f.write_text(yaml.safe_dump({"name": "osp", "system": str(osp), "stop": 1.0, **extra}))
    return f


def test_osp_system_matches_libcosim_running_the_same_file(osp, tmp_path):
    ref = run_libcosim("osp", osp.parent, [("first", VR_Y), ("second", VR_Y)])
    assert ref[-1, 1] == pytest.approx(3.0, abs=0.05)      # k = 3 from the file, settling
    s = run_scenario(_scenario(osp, tmp_path), tmp_path / "out", plot=False)
    assert s["status"] == "completed", s["error"]
    got = read_recording(tmp_path / "out")[["first.y", "second.y"]].to_numpy()[1:]
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14)


def test_run_directly_it_asks_for_a_scenario_with_a_stop(osp):
    with pytest.raises(UserError, match="has no stop time"):
        run_scenario(osp, None, plot=False)


def test_an_unknown_function_is_named_with_file_and_line(osp, tmp_path):
    text = osp.read_text().replace("<Connections>", "<Functions><Product name='s'/>"
                                   "</Functions>\n    <Connections>")
    osp.write_text(text)
    with pytest.raises(UserError) as e:
        run_scenario(_scenario(osp, tmp_path), None, plot=False)
    line = next(i + 1 for i, t in enumerate(text.splitlines()) if "<Functions>" in t)
    assert e.value.where == f"{osp}:{line}"
    assert "unsupported element <ospis:Product>: function type" in e.value.message
