"""Real-time loop: lateness and missed deadlines of the master next to a bare sleep loop.

For each rate (100 Hz and 1 kHz by default) the same wall-clock time is spent, in
alternating segments, in

* the **bare loop**: sleep until ``spin`` before each deadline, spin the rest,
  nothing else (the pacing strategy of :class:`cosim.master.WallClock`);
* the **cosim loop**: ``scenarios/case1_lookup.yaml`` (wave, lookup mooring,
  motor-winch, vessel, force ring, observer, PID: the study's case 1) at base step
  1/rate under a real-time :class:`~cosim.master.WallClock` (overrun policy
  catch-up), recorded to Parquet like a real run.

Lateness (s) is how late each step (or bare wake-up) started after its deadline; a
missed deadline is a start more than 10 % of a period late, for both loops. It
prints JSON with p50/p99/max lateness, missed deadlines, the p99 ratio and the goals
(p99 <= 1.5x the bare loop's; at 100 Hz <= 0.1 % missed), the load average before and
after, and, if ``tools/bench/proxy.py`` exists, its ``measure(seconds)`` result.
``cosim`` counts every step; ``cosim_steady`` leaves out the first ``--warmup`` s of
each segment, where the first macro step computes the drive's exact discretisation
(tens of ms, once per run) and the following steps catch up.

    python tools/bench/realtime.py [--seconds 60] [--rates 100,1000] [--segments 3]
                                   [--freeze-gc] [--priority N] [--lock-memory]

The hardening options apply to both loops alike (needs root or CAP_SYS_NICE; each
is reported applied or refused).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import subprocess
import tempfile
import time
from array import array
from pathlib import Path

from cosim.master.clock import percentiles, sleep_until
from cosim.master.hardening import Hardening
from cosim.observers import Recorder
from cosim.scenario import build, load
from cosim.scenario.schema import RealtimeSpec

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "case1_lookup.yaml"
SPIN_NS = 500_000          # WallClock's default spin_s


def bare_loop(period_ns: int, steps: int) -> array:
    """Lateness (s) of ``steps`` wake-ups paced like WallClock, with no work between."""
    now_ns, sleep = time.perf_counter_ns, time.sleep
    late = array("d")
    w0 = now_ns()
    for n in range(steps):
        deadline = w0 + n * period_ns
        now = sleep_until(deadline, now_ns, sleep, SPIN_NS)
        late.append((now - deadline) / 1e9)
    return late


def cosim_loop(rate: int, seconds: float, rt: dict) -> tuple[array, array, dict]:
    """Lateness and compute time (s) of case 1 run in real time for ``seconds``."""
    sc, src = load(SCENARIO)
    sc = sc.model_copy(update={"stop": seconds, "base_step": 1.0 / rate, "expect": [],
                               "plot": None, "realtime": RealtimeSpec(**rt)})
    ex = build(sc, src)
    with tempfile.TemporaryDirectory() as out:
        ex.add_observer(Recorder(out, sc.record.variables + ["master.*"]))
        r = ex.run()
    if r.status != "completed":
        raise RuntimeError(f"case 1 did not complete in real time: {r.error}")
    return ex.clock.lateness, ex.clock.compute, r.realtime


def stats(late: array, period_s: float) -> dict:
    missed = sum(1 for v in late if v > 0.1 * period_s)
    return {"steps": len(late), **{k: v for k, v in percentiles(late).items()},
            "missed_deadlines": missed, "missed_fraction": missed / len(late)}


def measure_rate(rate: int, seconds: float, segments: int, rt: dict,
                 warmup: float = 0.25) -> dict:
    period_ns = round(1e9 / rate)
    seg = seconds / segments
    seg_steps = round(seg * rate)
    seg = seg_steps / rate
    warm = round(warmup * rate)
    bare, loop, steady, compute, hardening = array("d"), array("d"), array("d"), array("d"), []
    for _ in range(segments):       # alternate, so both see the same load
        hard = Hardening(rt["priority"], lock_memory=rt["lock_memory"],
                         freeze_gc=rt["freeze_gc"])          # the same for both loops
        hard.apply()
        try:
            bare.extend(bare_loop(period_ns, seg_steps))
        finally:
            hard.restore()
        late, comp, report = cosim_loop(rate, seg, rt)
        loop.extend(late)
        steady.extend(late[warm:])
        compute.extend(comp)
        hardening = report["hardening"]
    out = {"period_s": 1 / rate, "seconds": seg * segments, "bare": stats(bare, 1 / rate),
           "cosim": stats(loop, 1 / rate), "cosim_steady": stats(steady, 1 / rate),
           "hardening": hardening}
    out["cosim"]["compute"] = percentiles(compute)
    for key in ("cosim", "cosim_steady"):
        c = out[key]
        c["p99_ratio"] = c["p99"] / out["bare"]["p99"] if out["bare"]["p99"] else None
        c["goal_p99_ratio_le_1_5"] = c["p99_ratio"] is not None and c["p99_ratio"] <= 1.5
        if rate == 100:
            c["goal_missed_le_0_1_percent"] = c["missed_fraction"] <= 0.001
    return out


def proxy_bench(seconds: float):
    path = Path(__file__).with_name("proxy.py")
    if not path.exists():
        return None
    spec = importlib.util.spec_from_file_location("bench_proxy", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.measure(seconds)


def load_now() -> dict:
    up = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    return {"loadavg": list(os.getloadavg()), "uptime": up}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="per rate and loop")
    ap.add_argument("--rates", default="100,1000", help="Hz, comma separated")
    ap.add_argument("--segments", type=int, default=3, help="alternations bare/cosim")
    ap.add_argument("--freeze-gc", action="store_true", help="both loops: freeze the GC")
    ap.add_argument("--priority", type=int, help="both loops: SCHED_FIFO priority")
    ap.add_argument("--lock-memory", action="store_true", help="both loops: mlockall")
    ap.add_argument("--warmup", type=float, default=0.25,
                    help="s at the start of each cosim segment left out of cosim_steady")
    ap.add_argument("--proxy-seconds", type=float, default=10.0)
    args = ap.parse_args()
    rt = {"overrun": "catch-up", "freeze_gc": args.freeze_gc, "priority": args.priority,
          "lock_memory": args.lock_memory}
    out = {"benchmark": "realtime", "python": platform.python_version(),
           "machine": platform.machine(), "cpus": os.cpu_count(),
           "loop": f"{SCENARIO.relative_to(ROOT)} (7 components, recorded to Parquet), "
                   "overrun catch-up", "bare": "sleep to 0.5 ms before the deadline, then spin",
           "missed": "a start more than 10 % of a period late",
           "load_before": load_now(), "rates": {}}
    for rate in (int(r) for r in args.rates.split(",")):
        out["rates"][str(rate)] = measure_rate(rate, args.seconds, args.segments, rt,
                                                args.warmup)
    out["proxy"] = proxy_bench(args.proxy_seconds)
    out["load_after"] = load_now()
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
