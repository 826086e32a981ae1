"""moordyn_mooring runs in its own `cosim serve` process (`remote: true`) and as an
exported FMU bit for bit as in-process."""

import pytest
import yaml

from cosim.observers import read_recording
from cosim.scenario import run_scenario

from mooring_helpers import LINE, make


def _run(tmp_path, name, remote):
    mooring = {"type": "moordyn_mooring", "parameters": {"file": str(LINE)}}
    if remote:
        mooring["remote"] = True
    sc = {"name": name, "stop": 0.5, "base_step": 0.001, "algorithm": "gauss-seidel",
          "order": ["wave", "mooring"],
          "components": {"wave": {"type": "wave_sine",
                                  "parameters": {"amplitude": 0.057, "period": 1.55}},
                         "mooring": mooring},
          "connections": ["wave.heave -> mooring.heave"],
          "record": {"variables": ["mooring.f_ref", "mooring.T1", "mooring.fx"]}}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(sc, sort_keys=False))
    s = run_scenario(path, tmp_path / name, plot=False)
    assert s["status"] == "completed", s["error"]
    return read_recording(tmp_path / name)


def test_remote_moordyn_is_bit_identical(tmp_path):
    local, remote = _run(tmp_path, "local", False), _run(tmp_path, "remote", True)
    assert len(local) == len(remote) == 501
    assert local.to_numpy().tobytes() == remote.to_numpy().tobytes()
    assert local["mooring.f_ref"].max() - local["mooring.f_ref"].min() > 0.5


def test_exported_fmu_matches_in_process(tmp_path):
    pytest.importorskip("pythonfmu")
    from fmpy import simulate_fmu

    from cosim.fmi.export import export_fmu

    fmu = export_fmu("moordyn_mooring", tmp_path / "m.fmu")
    r = simulate_fmu(str(fmu), stop_time=0.5, step_size=0.01, output_interval=0.01,
                     start_values={"file": str(LINE), "heave": 0.01},
                     output=["f_ref", "T1"])
    c = make("moordyn_mooring", heave=0.01)
    ref = [(c.f_ref, c.T1)]
    for k in range(50):
        c.do_step(k * 0.01, 0.01)
        ref.append((c.f_ref, c.T1))
    c.free()
    assert len(r) == 51
    # fmpy's communication times are sums of floats: equal to rounding, not bit for bit
    got = [float(v) for row in r for v in (row["f_ref"], row["T1"])]
    assert got == pytest.approx([v for pair in ref for v in pair], rel=1e-12)
    assert ref[-1][0] != ref[0][0]
