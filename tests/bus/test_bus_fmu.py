"""An FMU served on the bus steps bit-identically to the same FMU in-process."""

import json

import pytest

from cosim.bus import spawn_remote
from cosim.bus.protocol import description_to_json


@pytest.fixture(scope="module")
def winch_fmu(tmp_path_factory):
    build = pytest.importorskip("cosim.fmi.build")
    return build.build_fmu(build.FMU_SRC / "motor_winch", tmp_path_factory.mktemp("fmu"))


def test_remote_fmu_matches_in_process(winch_fmu):
    from cosim.fmi import FmuComponent
    local = FmuComponent(str(winch_fmu), "winch", {})
    remote = spawn_remote("winch", "fmu1", fmu=str(winch_fmu))
    try:
        md = local.description
        same = lambda d: json.dumps(description_to_json(d))  # noqa: E731 (NaN starts)
        assert same(remote.description) == same(md)
        ins = {v.name: v.vr for v in md.inputs}
        outs = [v.vr for v in md.outputs if v.type.value == "Real"]
        for c in (local, remote):
            c.setup_experiment(0.0, 1.0)
            c.enter_initialization_mode()
        for c in (local, remote):
            c.exit_initialization_mode()
        assert remote.get("parameter_set") == local.get("parameter_set")   # a String, via CTL
        first = local.get_real(outs)
        for n in range(200):
            u = [0.5 + 0.001 * n if name == "u" else 10.0 for name in ins]
            for c in (local, remote):
                c.set_real(list(ins.values()), u)
                c.do_step(n * 1e-3, 1e-3)
            assert remote.get_real(outs) == local.get_real(outs)
        assert local.get_real(outs) != first   # the winch did move
    finally:
        remote.free()
        local.free()


@pytest.mark.parametrize("version", [2, 3])
def test_a_served_fmu_that_asks_to_terminate_ends_the_run_like_in_process(tmp_path, version):
    """The END flag of OUTPUTS carries the FMU's request (and end time) to the master."""
    import sys
    import pandas as pd
    from cosim.cli import main
    sys.path.insert(0, str(__import__("bus_helpers").ROOT / "tests" / "fmi"))
    from fmi_test_fmus import build_test_fmu
    fmu = build_test_fmu("stopper", version, tmp_path)
    frames = []
    for remote in ("false", "true"):
        p = tmp_path / f"s_{remote}.yaml"
        p.write_text(f"stop: 1.0\nbase_step: 0.1\nrecord: {{variables: [s.x, s.n]}}\n"
                     f"components:\n  s:\n    fmu: {fmu}\n    parameters: {{stop_at: 0.35}}\n"
                     f"    remote: {remote}\n")
        out = tmp_path / f"out_{remote}"
        assert main(["run", str(p), "-o", str(out)]) == 0
        summary = json.loads((out / "summary.json").read_text())
        assert summary["status"] == "completed"
        frames.append(pd.read_parquet(summary["recording"]))
    local, served = frames
    assert local["time"].iloc[-1] == pytest.approx(0.35 if version == 2 else 0.4, abs=1e-12)
    pd.testing.assert_frame_equal(local, served)
