"""Whole scenarios: in-process vs every component remote, and a server lost mid-run."""

import os
import signal
import time

import pandas as pd
import pytest
import yaml

from cosim.bus.session import loopback_endpoint, open_session
from cosim.errors import UserError
from cosim.models.rig import CONNECTIONS, ORDER
from cosim.observers import read_recording
from cosim.scenario import run_scenario

TYPES = {"wave": "wave_sine", "ref": "constant", "winch": "motor_winch", "vessel": "heave_vessel",
         "ring": "force_ring", "observer": "force_observer", "ctrl": "force_controller"}
PARAMS = {"wave": {"amplitude": 0.057, "period": 1.55}, "ref": {"value": 5.0}}


def rig_yaml(path, algorithm, remote=None, stop=0.3, events=(), extra=None):
    """The rig loop as a scenario; ``remote(name) -> remote spec`` or None for in-process;
    ``extra``: more keys per component."""
    comps = {}
    for name in ORDER:
        spec = {"type": TYPES[name], "parameters": PARAMS.get(name, {}),
                **(extra or {}).get(name, {})}
        if remote is not None:
            spec["remote"] = remote(name)
        comps[name] = spec
    sc = {"name": path.stem, "stop": stop, "base_step": 0.001, "algorithm": algorithm,
          "components": comps, "connections": [f"{a} -> {b}" for a, b in CONNECTIONS],
          "record": {"format": "parquet"}, "events": list(events)}
    path.write_text(yaml.safe_dump(sc, sort_keys=False))
    return path


def _run(tmp_path, name, algorithm, remote=None, **kw):
    f = rig_yaml(tmp_path / f"{name}.yaml", algorithm, remote, **kw)
    s = run_scenario(f, tmp_path / name, plot=False)
    assert s["status"] == "completed", s["error"]
    return read_recording(tmp_path / name)


def _same_bits(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert list(a.columns) == list(b.columns) and len(a) == len(b) > 100
    if a.to_numpy().tobytes() != b.to_numpy().tobytes():
        diff = (a.to_numpy() != b.to_numpy()) & ~(a.isna().to_numpy() & b.isna().to_numpy())
        rows, cols = diff.nonzero()
        r, c = rows[0], cols[0]
        pytest.fail(f"recordings differ in {diff.sum()} cells; first at row {r} (t = "
                    f"{a['time'].iloc[r]}), column {a.columns[c]}: {a.iloc[r, c]!r} vs "
                    f"{b.iloc[r, c]!r}")


def test_jacobi_every_component_spawned_is_bit_identical(tmp_path):
    local = _run(tmp_path, "local", "jacobi")
    remote = _run(tmp_path, "remote", "jacobi", remote=lambda n: True)
    _same_bits(local, remote)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_sampled_remote_controller_and_observer_are_bit_identical(tmp_path, algorithm):
    # a 10 ms digital target (sampled, one with a computation delay) served over the bus
    extra = {"ctrl": {"step": 0.01, "sampled": True},
             "observer": {"step": 0.01, "sampled": True, "computation_delay": 0.002}}
    remote = {"ctrl": True, "observer": True}
    local = _run(tmp_path, "local", algorithm, extra=extra)
    spread = _run(tmp_path, "remote", algorithm, remote=remote.get, extra=extra)
    _same_bits(local, spread)
    causal = _run(tmp_path, "causal", algorithm,
                  extra={n: {"step": 0.01} for n in ("ctrl", "observer")})
    assert not local["ctrl.u"].equals(causal["ctrl.u"])


def test_gauss_seidel_every_component_on_a_router_is_bit_identical(tmp_path, serve):
    ep = loopback_endpoint()
    router = open_session(mode="router", listen=[ep])
    try:
        for name in ORDER:   # long-lived servers, found by name through the router
            serve(f"srv_{name}", "lab", TYPES[name], PARAMS.get(name, {}),
                  "--mode", "client", "--connect", ep)
        local = _run(tmp_path, "local", "gauss-seidel")
        remote = _run(tmp_path, "remote", "gauss-seidel", remote=lambda n: {
            "name": f"srv_{n}", "endpoint": ep, "run": "lab", "connect_timeout": 30})
        _same_bits(local, remote)
    finally:
        router.close()


class _KillAt:
    """Observer that SIGKILLs a server process after ``n`` macro steps."""

    def __init__(self, n, pid_of):
        self.n, self.pid_of, self.seen, self.killed_at = n, pid_of, 0, None

    def start(self, execution):
        self.pid = self.pid_of(execution)

    def observe(self, t_ns):
        self.seen += 1
        if self.seen == self.n:
            os.kill(self.pid, signal.SIGKILL)
            self.killed_at = time.monotonic()

    def stop(self, result):
        self.stopped_at = time.monotonic()


def test_server_killed_mid_run_stops_cleanly_with_exit_code_4(tmp_path):
    f = rig_yaml(tmp_path / "kill.yaml", "jacobi",
                 remote=lambda n: True if n == "vessel" else None, stop=20.0)
    text = yaml.safe_load(f.read_text())
    for n, spec in text["components"].items():
        if spec.get("remote") is None:
            spec.pop("remote", None)
    text["record"]["chunk_rows"] = 50
    f.write_text(yaml.safe_dump(text, sort_keys=False))
    kill = _KillAt(200, lambda ex: ex.system.component("vessel").server_pid)
    t0 = time.monotonic()
    s = run_scenario(f, tmp_path / "kill", plot=False, observers=[kill])
    assert s["status"] == "failed" and s["exit_code"] == 4
    assert "component 'vessel'" in s["error"] and "disappeared" in s["error"]
    assert kill.stopped_at - kill.killed_at < 3.0
    assert time.monotonic() - t0 < 20.0
    df = read_recording(tmp_path / "kill")
    # the recording holds the initial row and every completed step up to the loss
    assert 200 <= len(df) <= s["steps"] + 1 and s["steps"] < 20000
    assert df["time"].iloc[-1] == pytest.approx(s["steps"] * 1e-3)


def test_absent_remote_in_a_scenario_is_a_located_error_within_the_timeout(tmp_path):
    from cosim.cli import main
    f = tmp_path / "absent.yaml"
    f.write_text(yaml.safe_dump({
        "stop": 1.0, "base_step": 0.001,
        "components": {"g": {"type": "gain", "remote": {
            "name": "nobody", "endpoint": loopback_endpoint(), "connect_timeout": 1.0}}}}))
    t0 = time.monotonic()
    with pytest.raises(UserError) as info:
        run_scenario(f, tmp_path / "out", plot=False)
    assert time.monotonic() - t0 < 5.0
    assert "absent.yaml:" in str(info.value) and "cannot reach the bus" in str(info.value)
    assert main(["run", str(f), "-o", str(tmp_path / "out2"), "--no-plot"]) == 2


def test_spawned_remote_with_bad_parameters_is_a_located_error(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump({
        "stop": 1.0, "base_step": 0.001,
        "components": {"g": {"type": "gain", "parameters": {"kk": 1.0}, "remote": True}}}))
    with pytest.raises(UserError, match=r"(?s)bad.yaml:\d+: components.g.*no variable 'kk'"):
        run_scenario(f, tmp_path / "out", plot=False)
