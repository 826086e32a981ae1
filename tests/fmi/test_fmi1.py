"""FMI 1.0 co-simulation FMUs (libcosim's test systems use some): the ticker test
model's FMI 1.0 shell runs in a scenario next to its FMI 2 shell, with the same
bits, and its integrator against the closed form."""

import subprocess
import zipfile

import numpy as np
import pytest
import yaml

from cosim.fmi import FmuComponent
from cosim.fmi.fmi1 import Fmu1Component
from cosim.observers import read_recording
from cosim.scenario import run_scenario
from fmi_test_fmus import HERE


@pytest.fixture(scope="module")
def ticker1(tmp_path_factory):
    src = HERE / "fmus_src" / "ticker"
    out = tmp_path_factory.mktemp("ticker1")
    so = out / "ticker.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-I", str(src), "-o", str(so),
                    str(src / "fmi1.c")], check=True)
    fmu = out / "ticker1.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(src / "modelDescription1.xml", "modelDescription.xml")
        z.write(so, "binaries/linux64/ticker.so")
    return fmu


def test_an_fmi1_file_gives_an_fmi1_component(ticker1):
    c = FmuComponent(ticker1, "t", {"k": 3.0, "label": "one"})
    assert isinstance(c, Fmu1Component)
    vr = {v.name: v.vr for v in c.description.variables}
    assert c.description.variable("k").causality.value == "parameter"
    assert c.description.variable("y").depends_on is None      # FMI 1: unknown = all
    c.setup_experiment(0.0, 1.0)
    c.enter_initialization_mode()
    c.set_real([vr["u"]], [2.0])
    c.exit_initialization_mode()
    assert c.get_real([vr["y"]]) == [6.0] and c.get_string([vr["label"]]) == ["one"]
    c.do_step(0.0, 0.1)
    assert c.get_real([vr["x"]]) == [pytest.approx(0.2, abs=1e-15)]
    c.terminate()
    c.free()


def test_fmi1_and_fmi2_shells_of_one_model_record_the_same_bits(ticker1, ticker, tmp_path):
    params = {"k": 3.0, "period": 0.25, "u": 2.0}
    sc = {"name": "fmi1", "stop": 1.0, "base_step": 0.01, "algorithm": "jacobi",
          "components": {"one": {"fmu": str(ticker1), "parameters": params},
                         "two": {"fmu": str(ticker[2]), "parameters": params}},
          "events": [{"at": 0.5, "target": f"{n}.u", "set": -1.0} for n in ("one", "two")]}
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(sc))
    s = run_scenario(f, tmp_path / "out", plot=False)
    assert s["status"] == "completed", s["error"]
    rec = read_recording(tmp_path / "out")
    for v in ("y", "x", "n", "flag"):
        np.testing.assert_array_equal(rec[f"one.{v}"], rec[f"two.{v}"])
    t = rec["time"].to_numpy()
    last = np.floor(t / 0.25 + 1e-9) * 0.25          # x: integral of u since the last event
    want = np.where(t <= 0.5 + 1e-12, 2.0 * (t - last), -1.0 * (t - np.maximum(last, 0.5)))
    np.testing.assert_allclose(rec["one.x"], want, atol=1e-12)
    assert rec["one.n"].iloc[-1] == 4


@pytest.mark.parametrize("key, value, message", [
    ("k", "abc", "expected a Real for 'k', got 'abc'"),     # were ValueError/TypeError (exit 70)
    ("k", [1.0], "expected a Real for 'k', got \\[1.0\\]"),
    ("k", {"a": 1}, "expected a Real for 'k'"),
    ("y", 1.0, "'y' is continuous output; only parameters"),   # was the FMU's fmiSetReal error
    ("nope", 1.0, "has no variable 'nope'"),
])
def test_a_bad_fmi1_start_value_is_a_located_error(ticker1, key, value, message):
    from cosim.errors import UserError
    with pytest.raises(UserError, match=message) as e:
        Fmu1Component(ticker1, "t", {key: value})
    assert e.value.where == f"{ticker1}: parameters.{key}"
