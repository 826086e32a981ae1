"""Bad input to ``cosim fmu`` is a located exit 2; FMU instances are cleaned up on every path."""
from pathlib import Path

import pytest

from cosim.cli import main
from cosim.component import ComponentError
from cosim.errors import UserError
from cosim.fmi import FmuComponent

README = Path(__file__).resolve().parents[2] / "README.md"


def test_validate_a_file_that_is_not_a_zip(capsys):
    assert main(["fmu", "validate", str(README)]) == 2
    assert capsys.readouterr().err.strip() == \
        f"error: {README}: not an FMU: the file is not a zip archive"


def test_info_on_a_directory(tmp_path, capsys):
    assert main(["fmu", "info", str(tmp_path)]) == 2
    assert f"error: {tmp_path}: is a directory" in capsys.readouterr().err


def test_build_check_names_an_unknown_model(capsys):
    assert main(["fmu", "build", "--check", "nosuchmodel"]) == 2
    assert "no model directory nosuchmodel" in capsys.readouterr().err


def test_build_into_a_path_that_is_a_file(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["fmu", "build", "-o", str(blocker / "sub"), "lag", "--no-fmi3"]) == 2
    assert f"error: {blocker / 'sub'}: cannot create the output directory" in \
        capsys.readouterr().err


def test_unpack_failure_removes_the_temporary_directory(ticker, tmp_path, monkeypatch):
    import tempfile

    import fmpy
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))

    def broken(*a, **k):
        raise OSError("disk full")
    monkeypatch.setattr(fmpy, "extract", broken)
    with pytest.raises(UserError, match="cannot unpack FMU: disk full"):
        FmuComponent(ticker[2], "tk")
    assert not list(tmp_path.glob("cosim_fmu_tk_*"))


@pytest.mark.parametrize("version", [2, 3])
def test_no_free_instance_after_fatal(ticker, version, tmp_path, monkeypatch):
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    c = FmuComponent(ticker[version], "tk")
    calls = []
    real_free = c._fmu.freeInstance
    monkeypatch.setattr(c._fmu, "freeInstance", lambda: calls.append("free"))
    with pytest.raises(ComponentError, match="Fatal"):
        c._check(4, "fmi2DoStep")      # what a do_step returning fmi2Fatal runs into
    c.terminate()
    c.free()
    assert calls == []                                     # FMI: no call after Fatal
    assert not list(tmp_path.glob("cosim_fmu_tk_*"))       # the files are still removed
    with pytest.raises(ComponentError, match="after free"):
        c.do_step(0.0, 0.1)
    real_free()   # the test's own cleanup of the (healthy) instance


@pytest.mark.parametrize("name", ["lag.fmu", "lag_fmi3.fmu"])
def test_a_state_is_only_set_on_its_own_live_instance(fmu_dir, name):
    a, b = FmuComponent(fmu_dir / name, "a"), FmuComponent(fmu_dir / name, "b")
    try:
        for c in (a, b):
            c.setup_experiment()
            c.enter_initialization_mode()
            c.exit_initialization_mode()
        s = a.get_state()
        with pytest.raises(ComponentError, match="not a state of this FMU instance"):
            b.set_state(s)            # memory instance a owns, not b
        a.set_state(s)                # its own: fine
        s.release()
        assert s.ptr is None          # released: cannot be set again (no use after free)
        with pytest.raises(ComponentError, match="not a state of this FMU instance"):
            a.set_state(s)
    finally:
        a.free()
        b.free()


def test_a_bad_parameter_value_names_the_parameter(ticker):
    with pytest.raises(UserError) as e:
        FmuComponent(ticker[2], "tk", {"k": "fast"})
    assert e.value.message == "expected a Real for 'k', got 'fast'"
