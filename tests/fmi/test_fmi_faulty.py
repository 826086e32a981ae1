"""Faulty FMUs give clear, located errors; a failure mid-run stops cleanly with the recording flushed."""
import re
import zipfile

import pytest

from cosim.component import ComponentError
from cosim.errors import UserError
from cosim.fmi import FmuComponent


def rewrite(src, dst, edit=None, drop=()):
    """Copy FMU ``src`` to ``dst``, editing modelDescription.xml with ``edit(text)`` and dropping members."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for name in zin.namelist():
            if any(name.startswith(d) for d in drop):
                continue
            data = zin.read(name)
            if name == "modelDescription.xml" and edit:
                data = edit(data.decode()).encode()
            zout.writestr(name, data)
    return dst


def test_missing_file(tmp_path):
    path = tmp_path / "nope.fmu"
    with pytest.raises(UserError) as e:
        FmuComponent(path, "x")
    assert e.value.where == str(path) and "not found" in e.value.message


def test_not_a_zip(tmp_path):
    path = tmp_path / "bad.fmu"
    path.write_bytes(b"this is not a zip archive\x00\x01")
    with pytest.raises(UserError, match=r"bad\.fmu: not an FMU: the file is not a zip archive"):
        FmuComponent(path, "x")


def test_zip_without_model_description(tmp_path, ticker):
    path = rewrite(ticker[2], tmp_path / "nomd.fmu", drop=("modelDescription.xml",))
    with pytest.raises(UserError, match="no modelDescription.xml"):
        FmuComponent(path, "x")


def test_xml_syntax_error(tmp_path, ticker):
    path = rewrite(ticker[2], tmp_path / "syntax.fmu", edit=lambda s: s.replace("</ModelVariables>", ""))
    with pytest.raises(UserError, match=r"syntax\.fmu: (cannot read|invalid) modelDescription.xml"):
        FmuComponent(path, "x")


def test_invalid_model_description(tmp_path, ticker):
    # the output list points at a parameter, and two variables share a name
    def edit(s):
        s = s.replace('<Unknown index="6" dependencies=""/>', '<Unknown index="1" dependencies=""/>')
        return s.replace('name="period"', 'name="k"')
    path = rewrite(ticker[2], tmp_path / "invalid.fmu", edit=edit)
    with pytest.raises(UserError) as e:
        FmuComponent(path, "x")
    msg = str(e.value)
    assert msg.startswith(str(path)) and "invalid modelDescription.xml" in msg
    assert "k" in msg


def test_missing_binary(tmp_path, ticker):
    path = rewrite(ticker[2], tmp_path / "nobin.fmu", drop=("binaries/",))
    with pytest.raises(UserError, match="cannot load the FMU's binary"):
        FmuComponent(path, "x")


def test_wrong_guid_names_the_fmu_and_quotes_its_log(tmp_path, fmu_dir):
    path = rewrite(fmu_dir / "lag.fmu", tmp_path / "guid.fmu",
                   edit=lambda s: re.sub(r'guid="[^"]+"', 'guid="{0000}"', s))
    with pytest.raises(UserError) as e:   # bad input at the file, not a run-time failure
        FmuComponent(path, "lag1")
    assert e.value.where == str(path) and "wrong GUID" in e.value.message


def test_unknown_parameter_is_located(ticker):
    with pytest.raises(UserError) as e:
        FmuComponent(ticker[2], "tk", {"kk": 1.0})
    assert e.value.where.endswith("parameters.kk") and "did you mean k" in e.value.message


def test_bad_parameter_value(ticker):
    with pytest.raises(UserError, match="expected a Real"):
        FmuComponent(ticker[3], "tk", {"k": "fast"})


@pytest.mark.parametrize("version", [2, 3])
def test_error_mid_run_names_fmu_instance_and_time(ticker, version):
    c = FmuComponent(ticker[version], "tk", {"fail_time": 0.5})
    c.setup_experiment(0.0, 1.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    with pytest.raises(ComponentError) as e:
        for k in range(100):
            c.do_step(k * 0.01, 0.01)
    err = e.value
    assert err.component == "tk" and abs(err.time - 0.5) < 1e-9
    msg = str(err)
    fmi = f"fmi{version}"
    assert f"{fmi}DoStep returned {fmi}Error" in msg and f"ticker{version}.fmu" in msg
    assert "simulated failure" in msg and "t = 0.5 s" in msg
    c.terminate()            # skipped after an error, as FMI requires
    c.free()


@pytest.mark.parametrize("version", [2, 3])
def test_error_mid_run_stops_the_master_and_flushes_the_recording(tmp_path, ticker, version):
    from cosim import registry
    from cosim.master import Execution, System
    from cosim.observers import Recorder, read_recording

    system = System()
    system.add("src", registry.create("constant", "src", {"value": 1.0}))
    system.add("tk", FmuComponent(ticker[version], "tk", {"fail_time": 0.5}))
    system.connect("src.y", "tk.u")
    ex = Execution(system, algorithm="gauss-seidel", base_step=0.01, stop=1.0)
    rec = Recorder(tmp_path / "out", ["tk.x", "tk.y"], format="csv", chunk_rows=7)
    ex.add_observer(rec)
    result = ex.run()
    assert result.status == "failed" and result.exit_code == 3
    assert "component 'tk'" in result.error and "simulated failure" in result.error
    assert abs(result.t_end - 0.5) < 1e-9
    df = read_recording(tmp_path / "out")
    assert len(df) == 51 and abs(df["time"].iloc[-1] - 0.5) < 1e-9   # t = 0 .. 0.5, all flushed
    assert abs(df["tk.x"].iloc[-1] - 0.2) < 1e-9                      # reset at 0.3, +0.2


def test_bad_parameter_frees_the_instance(ticker, tmp_path, monkeypatch):
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    with pytest.raises(UserError):
        FmuComponent(ticker[2], "tk", {"k": "fast"})
    assert not list(tmp_path.glob("cosim_fmu_tk_*"))       # unpacked files removed


def test_parameter_coercion():
    from cosim.component import VarType
    from cosim.fmi.importer import _coerce
    assert _coerce(VarType.BOOLEAN, "false") is False and _coerce(VarType.BOOLEAN, 1) is True
    assert _coerce(VarType.INTEGER, 3.0) == 3 and _coerce(VarType.REAL, "2.5") == 2.5
    for vtype, bad in ((VarType.BOOLEAN, "maybe"), (VarType.BOOLEAN, 2), (VarType.INTEGER, 2.5),
                       (VarType.REAL, True)):
        with pytest.raises((ValueError, TypeError)):
            _coerce(vtype, bad)


SCENARIO = """\
name: faulty
stop: 1.0
base_step: 0.01
components:
  src: {{type: constant, parameters: {{value: 1.0}}}}
  tk:
    fmu: {fmu}
    parameters: {{fail_time: 0.5}}
connections:
  - src.y -> tk.u
record: {{variables: [tk.x], format: csv}}
"""


def test_cosim_run_stops_with_exit_3_and_keeps_the_recording(tmp_path, ticker, capsys):
    from cosim.cli import main
    from cosim.observers import read_recording
    yaml = tmp_path / "faulty.yaml"
    yaml.write_text(SCENARIO.format(fmu=ticker[2]))
    assert main(["run", str(yaml), "-o", str(tmp_path / "out"), "--no-plot"]) == 3
    out = capsys.readouterr()
    assert "simulated failure" in out.out + out.err and "component 'tk'" in out.out + out.err
    df = read_recording(tmp_path / "out")
    assert abs(df["time"].iloc[-1] - 0.5) < 1e-9


def test_cosim_run_missing_fmu_is_located_in_the_scenario(tmp_path):
    import subprocess
    import sys
    yaml = tmp_path / "missing.yaml"
    yaml.write_text(SCENARIO.format(fmu="nowhere/tk.fmu"))
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(yaml), "-o", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip() == f"error: {yaml}:7: components.tk.fmu: FMU file not found"
