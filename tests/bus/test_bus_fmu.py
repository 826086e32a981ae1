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
