"""Start values reach an FMU that resets its variables in fmi2SetupExperiment (as
20-sim's FMUs do, e.g. libcosim's KnuckleBoomCrane test FMU): cosim sets them after
instantiation and again in initialization mode (both allowed by FMI 2; libcosim sets
them only there)."""

import shutil

import pytest

from cosim.fmi.build import COMMON, package_fmu
from cosim.fmi.importer import FmuComponent
from fmi_test_fmus import HERE

RESET = "((Inst *)c)->time = start; return fmi2OK;"


@pytest.fixture(scope="module")
def resetting_ticker(tmp_path_factory):
    """The ticker test FMU, changed to reset k, u, ... to their defaults in
    fmi2SetupExperiment."""
    src = HERE / "fmus_src" / "ticker"
    out = tmp_path_factory.mktemp("resetting")
    c = (src / "fmi2.c").read_text()
    assert RESET in c
    (out / "fmi2.c").write_text(c.replace(RESET, "ticker_reset(&((Inst *)c)->s); " + RESET))
    shutil.copy(src / "ticker.h", out / "ticker.h")
    return package_fmu((src / "modelDescription2.xml").read_text(), [out / "fmi2.c"],
                       [out, HERE / "fmus_src" / "common", COMMON], out / "resetting.fmu")


def test_start_values_survive_a_reset_in_setup_experiment(resetting_ticker):
    comp = FmuComponent(resetting_ticker, "t", {"k": 5.0, "u": 3.0, "label": "mine"})
    vr = {v.name: v.vr for v in comp.description.variables}
    comp.setup_experiment(0.0, 1.0)
    comp.enter_initialization_mode()
    comp.exit_initialization_mode()
    assert comp.get_real([vr["k"], vr["y"]]) == [5.0, 15.0]     # not the defaults 2, 0
    assert comp.get_string([vr["label"]]) == ["mine"]
    comp.do_step(0.0, 0.1)
    assert comp.get_real([vr["x"]]) == [pytest.approx(0.3, abs=1e-12)]
    comp.terminate()
    comp.free()
