"""``cosim fmu build|export|info|validate`` and the fmu_chain benchmark (smoke)."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.cli import main

REPO = Path(__file__).resolve().parents[2]


def test_info_prints_the_variables_table(fmu_dir, capsys):
    assert main(["fmu", "info", str(fmu_dir / "heave_vessel.fmu")]) == 0
    out = capsys.readouterr().out
    assert "FMI 2.0 co-simulation" in out and "state get/set: yes" in out
    assert any(line.split()[:4] == ["T", "13", "Real", "output"] for line in out.splitlines())
    assert "z_osc l_w v_w" in out          # the declared feed-through


def test_validate_reports_valid_and_invalid(fmu_dir, tmp_path, capsys):
    assert main(["fmu", "validate", str(fmu_dir / "lag.fmu"), str(fmu_dir / "lag_fmi3.fmu")]) == 0
    assert capsys.readouterr().out.count(": valid") == 2
    import zipfile
    bad = tmp_path / "bad.fmu"
    with zipfile.ZipFile(fmu_dir / "lag.fmu") as zin, zipfile.ZipFile(bad, "w") as zout:
        for n in zin.namelist():
            data = zin.read(n)
            if n == "modelDescription.xml":
                data = data.replace(b'<Real start="0.0"/>', b"<Real/>", 1)  # input without start
            zout.writestr(n, data)
    assert main(["fmu", "validate", str(bad)]) == 1
    assert "problem" in capsys.readouterr().out


def test_missing_file_exits_2_with_located_message(tmp_path, capsys):
    assert main(["fmu", "info", str(tmp_path / "x.fmu")]) == 2
    assert f"error: {tmp_path / 'x.fmu'}: FMU file not found" in capsys.readouterr().err


def test_build_check_and_export(tmp_path, capsys):
    assert main(["fmu", "build", "--check"]) == 0
    out = tmp_path / "pi.fmu"
    assert main(["fmu", "export", "fmi_test_pi", "--import", "fmi_demo_types", "-o", str(out)]) == 0
    assert main(["fmu", "validate", str(out)]) == 0


def test_build_script_builds_one_model(tmp_path):
    r = subprocess.run([sys.executable, str(REPO / "tools" / "build_fmus.py"), "lag", "--no-fmi3",
                        "-o", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "lag.fmu").exists() and not (tmp_path / "lag_fmi3.fmu").exists()


def test_fmu_chain_bench_smoke(capsys):
    sys.path.insert(0, str(REPO / "tools" / "bench"))
    import fmu_chain
    assert fmu_chain.main(["--n", "3", "--stop", "0.05", "--repeat", "1"]) == 0
    report = json.loads(capsys.readouterr().out)
    us = report["us_per_fmu_step"]
    assert {"cosim_jacobi", "cosim_gauss_seidel", "cosim_adapter_loop", "fmpy_loop"} <= set(us)
    finals = report["final_output"]
    # same algorithm, same numbers: Jacobi = libcosim, Gauss-Seidel = the sequential loops
    assert finals["cosim_gauss_seidel"] == finals["fmpy_loop"] == finals["cosim_adapter_loop"]
    if "libcosim" in finals:
        assert finals["cosim_jacobi"] == pytest.approx(finals["libcosim"], abs=1e-15)
