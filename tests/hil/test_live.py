"""The live loop over Zenoh: master + device bridge processes on loopback (scouting off).

Real time on a shared 2-core machine: the loop runs at 500 Hz (the rate it holds
under load here), each test a few seconds; bounds on measured times carry a
margin for scheduling and say what they measure.
"""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

zenoh = pytest.importorskip("zenoh")

from cosim.bus import codec, keys  # noqa: E402
from cosim.bus.session import loopback_endpoint, open_session  # noqa: E402
from cosim.device.protocol import ESTOP, SAFE, WATCHDOG  # noqa: E402
from cosim.observers import read_recording  # noqa: E402
from cosim.scenario import run_scenario  # noqa: E402

from hil_helpers import ROOT, wait_for  # noqa: E402

SCENARIO = ROOT / "scenarios" / "case1_hil.yaml"
RIG = ROOT / "devices" / "case1_rig.yaml"
MARGIN = 0.5      # s, scheduling slack for measured reaction times (stalls of 0.2 s seen here)


def scenario_on(tmp_path, endpoint, run, stop=8.0, extra=""):
    """case1_hil.yaml with the proxy pointed at a running bridge (``extra``: appended)."""
    text = SCENARIO.read_text().replace("bridge: ../devices/case1_rig.yaml",
                                        f"endpoint: {endpoint}\n      run: {run}")
    text = text.replace("stop: 6.0", f"stop: {stop}") + extra
    p = tmp_path / "hil.yaml"
    p.write_text(text)
    return p


@pytest.fixture
def bridge(tmp_path):
    """``bridge(run) -> (Popen, endpoint)``: `cosim device` on its own loopback port."""
    procs = []

    def start(run, config=RIG):
        ep = loopback_endpoint()
        log = open(tmp_path / f"bridge-{run}.log", "w")
        p = subprocess.Popen([sys.executable, "-m", "cosim.device.cli", "device", str(config),
                              "--run", run, "--listen", ep], cwd=ROOT, stdout=log,
                             stderr=subprocess.STDOUT, env={**os.environ, "PYTHONUNBUFFERED": "1"})
        p.log_path = tmp_path / f"bridge-{run}.log"
        procs.append((p, log))
        assert wait_for(lambda: "ready on" in p.log_path.read_text() or p.poll() is not None,
                        timeout=30), "bridge did not start"
        assert p.poll() is None, p.log_path.read_text()
        return p, ep
    yield start
    for p, log in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
        p.wait(10)
        log.close()


class Watch:
    """A third session on the bridge's endpoint: every SAMPLE/COMMAND/e-stop with its
    local arrival time (time.monotonic_ns)."""

    def __init__(self, endpoint, run, device="rig"):
        self.session = open_session(mode="client", connect=[endpoint], listen=[],
                                    connect_timeout=10)
        self.samples, self.commands, self.estops = [], [], []
        k = lambda ch: keys.device_key(run, device, ch)  # noqa: E731
        now = time.monotonic_ns
        self.subs = [
            self.session.declare_subscriber(k("sample"), lambda s: self.samples.append(
                (now(), codec.decode(s.payload.to_bytes())))),
            self.session.declare_subscriber(k("command"), lambda s: self.commands.append(
                (now(), codec.decode(s.payload.to_bytes())))),
            self.session.declare_subscriber(keys.estop_key(run),
                                            lambda s: self.estops.append(now()))]

    def first(self, items, cond, after=0):
        return next((t for t, m in list(items) if t >= after and cond(m)), None)

    def close(self):
        self.session.close()


def on_time(df, h, settle=0.15):
    """Steps not within ``settle`` s after a command gap above 3 steps (the master was
    late: a stall of the shared machine's scheduler, then a catch-up burst) or a sample
    older than 5 steps (the bridge was)."""
    t = df["time"].to_numpy()
    late = t[(df["rig.command_gap"].to_numpy() > 3 * h)
             | (df["rig.sample_age"].to_numpy() > 5 * h)]
    ok = np.ones(len(t), bool)
    for x in late:
        ok &= ~((t >= x - h) & (t <= x + settle))
    return ok


def test_real_time_loop_tracks_the_reference_through_the_proxy(tmp_path):
    """case1_hil: 6 s at 500 Hz, the emulated rig behind a proxy in its own process.

    Case 1's tolerances on the true line tension over [2, 6] s, RMS error <= 0.15 N and
    max error <= 0.3 N, over the steps where the loop held real time
    (a scheduler stall of this shared machine shows as one spike; the steps it
    disturbs are found from the recorded command gaps and sample ages; at least 40 %
    of the steps must be on time)."""
    s = run_scenario(SCENARIO, tmp_path, plot=False)
    assert s["status"] == "completed", s["error"]
    got = {o["name"]: o for o in s["expectations"]}
    df = read_recording(tmp_path)
    assert len(df) == 3001
    w = (df["time"] >= 2.0).to_numpy()
    err = (df["rig.T"] - df["mooring.f_ref"]).abs().to_numpy()
    ok = on_time(df, 0.002) & w
    assert ok.sum() >= 0.4 * w.sum(), (
        f"the machine did not hold real time: only {ok.sum()} of {w.sum()} steps on time")
    rms = float(np.sqrt(np.mean(err[ok] ** 2)))
    print(f"max error {err[w].max():.3f} N over all steps, {err[ok].max():.3f} N over the "
          f"{ok.sum()} of {w.sum()} on time; RMS {got['tracking RMS']['value']:.3f} N, "
          f"{rms:.3f} N on time")
    assert err[ok].max() <= 0.3
    assert rms <= 0.15
    assert df["rig.device_flags"].iloc[-1] == 0          # commands applied to the end
    assert df["rig.sample_gaps"].iloc[-1] < 0.01 * len(df)
    assert df["rig.command_gap"].median() == pytest.approx(0.002, abs=0.0005)
    assert not (tmp_path / "faults.jsonl").exists()


def test_sigkill_of_the_bridge_stops_the_run_lost_with_the_recording_intact(tmp_path, bridge):
    run = "killbridge"
    proc, ep = bridge(run)
    path = scenario_on(tmp_path, ep, run)
    probe = {}

    class Probe:
        def start(self, ex):
            probe["proxy"] = ex.system.entries["rig"].component

        def observe(self, t_ns):
            if t_ns >= 2_000_000_000 and "kill" not in probe:
                probe["kill"] = time.monotonic_ns()
                proc.send_signal(signal.SIGKILL)

        def stop(self, result):
            pass
    s = run_scenario(path, tmp_path / "out", plot=False, observers=[Probe()])
    assert (s["status"], s["exit_code"]) == ("lost", 4), s["error"]
    kinds = [f["kind"] for f in s["faults"]]
    assert kinds[0] in ("liveliness", "stale")
    proxy = probe["proxy"]
    reaction = (proxy.t_safe_ns - probe["kill"]) / 1e9
    print(f"bridge SIGKILL -> master safe state: {reaction * 1e3:.1f} ms ({kinds[0]})")
    assert 0 <= reaction <= 0.5 + 0.002 + MARGIN            # stale_after + one step
    df = read_recording(tmp_path / "out")
    assert 2.0 <= df["time"].iloc[-1] <= s["t_end"]
    faults = [json.loads(x) for x in (tmp_path / "out" / "faults.jsonl").read_text().splitlines()]
    assert faults[0]["kind"] == kinds[0] and faults[0]["action"] == "stop"
    meta = json.loads((tmp_path / "out" / "metadata.json").read_text())
    assert meta["status"] == "lost"


def start_master(tmp_path, ep, run):
    """``cosim run`` (30 s) on the bridge at ``ep`` and a Watch; returns once the device
    has applied 500 commands."""
    path = scenario_on(tmp_path, ep, run, stop=30.0)
    watch = Watch(ep, run)
    master = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", str(path), "-o",
                               str(tmp_path / "out"), "--no-plot"], cwd=ROOT,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if not wait_for(lambda: any(m.dt_ns > 500 for _, m in watch.samples), timeout=30):
        master.kill()
        watch.close()
        pytest.fail(f"the loop did not start: {master.communicate()[0]}")
    return watch, master


def test_sigkill_of_the_master_the_device_goes_safe_by_its_watchdog(tmp_path, bridge):
    run = "killmaster"
    proc, ep = bridge(run)
    watch, master = start_master(tmp_path, ep, run)
    try:
        time.sleep(0.5)
        t_kill = time.monotonic_ns()
        master.send_signal(signal.SIGKILL)
        master.wait(10)
        assert wait_for(lambda: watch.first(watch.samples, lambda m: m.flags & WATCHDOG, t_kill),
                        timeout=5)
        t_safe = watch.first(watch.samples, lambda m: m.flags & WATCHDOG, t_kill)
        last_cmd = max(t for t, _ in watch.commands)
    finally:
        if master.poll() is None:
            master.kill()
        watch.close()
    reaction = (t_safe - t_kill) / 1e9
    silence = (t_safe - last_cmd) / 1e9
    print(f"master SIGKILL -> device watchdog safe: {reaction * 1e3:.1f} ms after the kill, "
          f"{silence * 1e3:.1f} ms after the last command (watchdog 500 ms, 500 Hz)")
    # not before its watchdog time; the watcher stamps the last command and the safe sample
    # on its own receipt, so their delivery jitter (a few ms under load) is allowed for
    assert silence >= 0.5 - 0.01
    assert reaction <= 0.5 + 2 * 0.002 + MARGIN
    assert proc.poll() is None                     # the bridge lives on, safe


def test_estop_from_a_third_process_sends_both_sides_safe(tmp_path, bridge):
    run = "estop1"
    proc, ep = bridge(run)
    watch, master = start_master(tmp_path, ep, run)
    try:
        r = subprocess.run([sys.executable, "-m", "cosim.cli", "estop", run, "--connect", ep,
                            "--reason", "test"], cwd=ROOT, capture_output=True, text=True,
                           timeout=30)
        assert r.returncode == 0, r.stderr
        out, _ = master.communicate(timeout=30)
    finally:
        if master.poll() is None:
            master.kill()
    t_e = watch.estops[0]
    dev = watch.first(watch.samples, lambda m: m.flags & ESTOP, t_e)
    mst = watch.first(watch.commands, lambda m: m.flags & SAFE, t_e)
    watch.close()
    assert master.returncode == 5, out
    print(f"e-stop -> device safe {(dev - t_e) / 1e6:.1f} ms, master safe command "
          f"{(mst - t_e) / 1e6:.1f} ms")
    assert (dev - t_e) / 1e9 <= 2 * 0.002 + MARGIN
    assert (mst - t_e) / 1e9 <= 2 * 0.002 + MARGIN
    faults = [json.loads(x) for x in (tmp_path / "out" / "faults.jsonl").read_text().splitlines()]
    assert faults[0]["kind"] == "estop" and "test" in faults[0]["message"]
    assert proc.poll() is None


def test_a_command_beyond_the_bridges_limit_is_refused_and_stops_the_run(tmp_path, bridge):
    """docs/hil_recipe.md step 2: a 3 V command against a 2 V limit (the run stops at ~1 s)."""
    rig = tmp_path / "rig.yaml"
    rig.write_text(RIG.read_text().replace("u: {min: -10.0, max: 10.0}",
                                           "u: {min: -2.0, max: 2.0}"))
    run = "limit1"
    proc, ep = bridge(run, rig)
    path = scenario_on(tmp_path, ep, run, stop=6.0, extra="""\
events:
  - {at: 1.0, target: ctrl.enable, set: 0}
  - {at: 1.0, target: ctrl.u_manual, set: 3.0}
""")
    s = run_scenario(path, tmp_path / "out", plot=False)
    assert (s["status"], s["exit_code"]) == ("safe_stop", 5), s["error"]
    f = s["faults"][0]
    assert f["kind"] == "device" and "limit" in f["message"]
    assert 1.0 <= f["t"] < 1.0 + 0.1 + MARGIN               # not before the event, soon after
    time.sleep(0.2)
    log = proc.log_path.read_text()
    assert "refused: u = 3 above its maximum 2" in log
