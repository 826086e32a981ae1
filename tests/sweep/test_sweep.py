"""Sweeps on Dask: the same metrics as each case run alone, failures recorded,
resume, an external scheduler, located errors in the sweep file."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

pytest.importorskip("distributed")

from cosim.cli import main
from cosim.errors import UserError
from cosim.observers import read_recording
from cosim.scenario.runner import run_scenario
from cosim.sweep import catalog, load, read_catalog, run_sweep

ROOT = Path(__file__).resolve().parents[2]
BASE = ROOT / "scenarios" / "case1_steps.yaml"
KP = [4.0, 6.0, 8.0, 10.0]
OMEGA = [20.0, 40.0, 60.0, 90.0]
STOP = 2.3          # the ZOH reference steps at 2 s: one step response per case
METRICS = [
    {"name": "settling", "metric": "settling_time", "signal": "vessel.T", "reference": "ref.y",
     "window": [2.0, 2.3], "band": 0.02, "max": 0.15},
    {"name": "rms", "metric": "rms_error", "signal": "vessel.T", "reference": "ref.y",
     "window": [0.5, 2.3]},
    {"name": "peak u", "metric": "max", "signal": "ctrl.u"},
]


def write_sweep(tmp_path: Path, **design) -> Path:
    doc = {"name": "rig", "scenario": str(BASE), "set": {"stop": STOP, "expect": []},
           "metrics": METRICS, "timeout": 60, **design}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def grid_sweep(tmp_path: Path) -> Path:
    return write_sweep(tmp_path, grid={"ctrl.kp": KP, "observer.omega_o": OMEGA})


@pytest.fixture(scope="module")
def rig_campaign(tmp_path_factory):
    """The 16-case rig sweep, run once on a 2-worker loopback LocalCluster."""
    tmp = tmp_path_factory.mktemp("rig")
    path = grid_sweep(tmp)
    summary = run_sweep(load(path), tmp / "out", workers=2)
    return path, tmp / "out", summary


def alone(tmp_path: Path, kp: float, omega: float) -> dict:
    """The oracle: the same case edited by hand into a scenario file, run in-process."""
    data = yaml.safe_load(BASE.read_text())
    data["stop"] = STOP
    data["components"]["ctrl"]["parameters"]["kp"] = kp
    data["components"]["observer"]["parameters"]["omega_o"] = omega
    data["expect"] = [dict(m, max=m.get("max", sys.float_info.max)) for m in METRICS]
    path = tmp_path / f"alone_{kp}_{omega}.yaml"
    path.write_text(yaml.safe_dump(data))
    s = run_scenario(path, tmp_path / f"alone_{kp}_{omega}", plot=False)
    assert s["status"] == "completed"
    return {o["name"]: o["value"] for o in s["expectations"]}


def test_rig_sweep_gives_the_metrics_of_each_case_run_alone(rig_campaign, tmp_path):
    path, out, summary = rig_campaign
    assert summary["cases"] == 16 and summary["run"] == 16
    assert summary["status"] == {"completed": 16}
    df, meta = read_catalog(out)
    assert meta["parameters"] == ["ctrl.kp", "observer.omega_o"]
    assert meta["metrics"] == ["settling", "rms", "peak u"]
    assert list(df["index"]) == list(range(16))
    assert sorted(zip(df["ctrl.kp"], df["observer.omega_o"])) == sorted(
        (k, w) for k in KP for w in OMEGA)
    # every case ran in a worker process, not in this one; both workers took part
    pids = {json.loads((out / "cases" / c / "result.json").read_text())["pid"] for c in df["case"]}
    assert os.getpid() not in pids and len(pids) == 2
    for _, row in df.iterrows():
        ref = alone(tmp_path, row["ctrl.kp"], row["observer.omega_o"])
        for m in meta["metrics"]:
            assert row[m] == ref[m], (row["index"], m)
        assert Path(row["recording"]).exists()
    # the gain matters: the metrics are not the same in every case
    assert df["peak u"].nunique() == 16 and df["rms"].nunique() > 1
    assert df["passed"].notna().all()
    assert row["passed"] == (ref["settling"] <= 0.15)


def test_resume_runs_only_the_cases_not_done(rig_campaign, tmp_path):
    path, out, _ = rig_campaign
    before, _ = read_catalog(out)
    again = run_sweep(load(path), out)            # all done: no cluster, nothing run
    assert again["run"] == 0 and again["skipped"] == 16
    lost = list(before["case"][[1, 7, 12]])       # as if the campaign had been killed
    for key in lost:
        (out / "cases" / key / "result.json").unlink()
    resumed = run_sweep(load(path), out, workers=1)
    assert resumed["run"] == 3 and resumed["skipped"] == 13
    after, meta = read_catalog(out)
    assert list(after["case"]) == list(before["case"])
    kept = ~after["case"].isin(lost)
    assert (after["run_id"][kept] == before["run_id"][kept]).all()    # not run again
    assert (after["run_id"][~kept] != before["run_id"][~kept]).all()  # run again...
    for m in meta["metrics"]:                                        # ...to the same values
        assert (after[m] == before[m]).all()


def test_report_writes_the_figures_and_a_summary_of_the_catalog(rig_campaign, tmp_path, capsys):
    _, out, _ = rig_campaign
    assert main(["sweep", "report", str(out), "-o", str(tmp_path / "fig")]) == 0
    printed = capsys.readouterr().out
    names = sorted(p.name for p in (tmp_path / "fig").iterdir())
    assert names == ["metric_peak_u.png", "metric_rms.png", "metric_settling.png",
                     "passfail.png", "summary.txt"]
    for n in names[:-1]:
        assert (tmp_path / "fig" / n).read_bytes()[:4] == b"\x89PNG"
    df, _ = read_catalog(out)
    text = (tmp_path / "fig" / "summary.txt").read_text()
    assert text.splitlines()[0] == "sweep rig: 16 cases" and "status: 16 completed" in text
    assert f"passed: {int(df['passed'].sum())} of 16" in text
    best = df.loc[df["settling"].idxmin()]
    assert (f"settling: {df['settling'].min():.4g} .. {df['settling'].max():.4g}; lowest at case "
            f"{best['index']} (ctrl.kp={best['ctrl.kp']:.6g}, observer.omega_o="
            f"{best['observer.omega_o']:.6g})") in text
    assert text.strip() in printed


def test_cosim_sweep_prints_progress_and_a_summary_and_exits_0_when_all_pass(tmp_path, capsys):
    path = write_sweep(tmp_path, grid={"ctrl.kp": [6.0, 7.0]})
    doc = yaml.safe_load(path.read_text())
    doc["record"] = False                   # the catalog only, no recordings kept
    path.write_text(yaml.safe_dump(doc))
    assert main(["sweep", str(path), "-o", str(tmp_path / "out"), "--workers", "1"]) == 0
    cap = capsys.readouterr()
    assert "[1/2] " in cap.err and "[2/2] " in cap.err and "eta" in cap.err
    assert "2 completed" in cap.out and "passed    2 of 2" in cap.out
    df, _ = read_catalog(tmp_path / "out")
    assert df["recording"].isna().all()
    assert not list((tmp_path / "out" / "cases").glob("*/recording*"))
    assert main(["sweep", str(path), "-o", str(tmp_path / "out")]) == 0     # all done already
    assert "2 already done" in capsys.readouterr().out


def test_the_case_key_is_the_resolved_scenario(tmp_path):
    a = load(grid_sweep(tmp_path))
    keys = [c.key for c in a.cases]
    assert len(set(keys)) == 16
    # the same cases in another order and another sweep file: the same keys
    b = load(write_sweep(tmp_path, cases=[{"observer.omega_o": w, "components.ctrl.parameters.kp": k}
                                          for w in OMEGA for k in KP]))
    assert sorted(c.key for c in b.cases) == sorted(keys)


def test_a_case_that_raises_or_hangs_is_recorded_and_the_campaign_goes_on(tmp_path):
    path = write_sweep(tmp_path, cases=[{"ctrl.kp": 7.0},
                                        {"ctrl.kp": "seven"},     # raises in the worker
                                        {"stop": 1e6},            # runs past its timeout
                                        {"ctrl.kp": 6.0},
                                        # a safety stop: the run ends early, recorded
                                        {"safety": {"limits": [{"signal": "vessel.T",
                                                                "max": 5.5}]}}])
    doc = yaml.safe_load(path.read_text())
    doc["timeout"] = 5.0
    path.write_text(yaml.safe_dump(doc))
    s = run_sweep(load(path), tmp_path / "out", workers=2)
    df, _ = read_catalog(tmp_path / "out")
    assert list(df["status"]) == ["completed", "error", "timeout", "completed", "failed"]
    assert "vessel.T" in df["error"][4] and np.isnan(df["rms"][4])
    assert "seven" in df["error"][1] or "kp" in df["error"][1]
    assert "timed out after 5 s" in df["error"][2]
    assert df["wall_time"][2] >= 5.0
    assert np.isfinite(df["rms"][[0, 3]]).all() and np.isnan(df["rms"][[1, 2]]).all()
    assert s["status"] == {"completed": 2, "error": 1, "timeout": 1, "failed": 1}
    # the timed-out case's recording was flushed up to where it stopped
    rec = read_recording(tmp_path / "out" / "cases" / df["case"][2])
    assert 0.0 < rec["time"].iloc[-1] < 1e6
    # cosim sweep exits 1 for a campaign with failed cases (all done: nothing is run)
    assert main(["sweep", str(path), "-o", str(tmp_path / "out")]) == 1


def test_a_task_that_never_answers_is_recorded_as_timed_out_and_its_worker_restarted(
        tmp_path, monkeypatch):
    """Paced at 1/1000 of real time, the case's loop only calls back every 256 s of
    wall time, so its own deadline cannot fire: the driver gives up on the task."""
    from cosim.sweep import engine
    monkeypatch.setattr(engine, "GRACE", 2.0)
    path = write_sweep(tmp_path, cases=[{"real_time": 0.001}, {"ctrl.kp": 7.0}])
    doc = yaml.safe_load(path.read_text())
    doc["timeout"] = 1.0
    path.write_text(yaml.safe_dump(doc))
    t0 = time.monotonic()
    s = run_sweep(load(path), tmp_path / "out", workers=1)
    assert time.monotonic() - t0 < 60
    df, _ = read_catalog(tmp_path / "out")
    assert list(df["status"]) == ["timeout", "completed"]     # the next case ran after it
    assert "no answer 3 s after the case started" in df["error"][0]
    assert s["status"] == {"timeout": 1, "completed": 1}


def test_killing_a_worker_mid_campaign_loses_no_finished_case(tmp_path):
    import signal

    import psutil
    from cosim.sweep.engine import client_for
    path = write_sweep(tmp_path, grid={"ctrl.kp": [5.0, 6.0, 7.0, 8.0, 9.0, 10.0]})
    client, cluster = client_for(workers=2)
    done_at_kill: dict = {}
    killed: set = set()

    def kill_the_busy_worker(n, total, result):
        if done_at_kill:
            return
        pids = set(client.run(os.getpid).values())
        busy = pids - {result["pid"]}    # the worker that just finished idles until the next submit
        for pid in busy:
            os.kill(pid, signal.SIGKILL)
            psutil.Process(pid).wait(timeout=30)
        killed.update(busy)
        # finished: every case with a result once the worker is gone (it may have
        # finished one more case just before the kill)
        done_at_kill.update({k: r["run_id"] for k, r in catalog.read_results(out).items()})

    out = tmp_path / "out"
    try:
        client.wait_for_workers(2, timeout=60)
        s = run_sweep(load(path), out, client=client, on_result=kill_the_busy_worker)
    finally:
        client.close()
        cluster.close()
    assert done_at_kill and s["cases"] == 6
    after = catalog.read_results(out)
    for key, run_id in done_at_kill.items():        # finished cases are kept as they were
        assert after[key]["status"] == "completed" and after[key]["run_id"] == run_id
    later = {r["pid"] for k, r in after.items() if k not in done_at_kill}
    assert len(killed) == 1 and not killed & later
    # the killed case was run again on the restarted worker, or recorded as an error...
    assert set(s["status"]) <= {"completed", "error"} and sum(s["status"].values()) == 6
    # ...which a second run completes
    again = run_sweep(load(path), out, retry_failed=True, workers=1)
    assert again["status"] == {"completed": 6}
    assert again["run"] == s["status"].get("error", 0)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_an_external_scheduler_and_worker_give_the_same_catalog(rig_campaign, tmp_path):
    """Half the rig grid (kp x 2 bandwidths, as a list of cases in another file)."""
    _, out, _ = rig_campaign
    path = write_sweep(tmp_path, cases=[{"ctrl.kp": k, "observer.omega_o": w}
                                        for k in KP for w in OMEGA[:2]])
    port = _free_port()
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [subprocess.Popen(dask + ["--host", "127.0.0.1", "--port", str(port),
                                      "--no-dashboard"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", f"tcp://127.0.0.1:{port}",
             "--host", "127.0.0.1", "--nthreads", "1", "--nworkers", "2", "--no-dashboard"],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        client = Client(f"tcp://127.0.0.1:{port}", timeout=30)
        try:
            client.wait_for_workers(2, timeout=60)
            s = run_sweep(load(path), tmp_path / "out", client=client)
        finally:
            client.close()
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
    assert s["run"] == 8
    a, _ = read_catalog(out)
    b, _ = read_catalog(tmp_path / "out")
    same = [c for c in a.columns if c not in ("index", "wall_time", "run_id", "output",
                                              "recording")]
    a = a[a["case"].isin(b["case"])].set_index("case").loc[b["case"]].reset_index()
    assert len(a) == 8
    pd.testing.assert_frame_equal(a[same], b[same])


def test_an_unreachable_scheduler_is_a_clear_error(tmp_path):
    from cosim.sweep.engine import client_for
    with pytest.raises(UserError, match="cannot reach the Dask scheduler"):
        client_for(scheduler=f"tcp://127.0.0.1:{_free_port()}", connect_timeout=1.0)
