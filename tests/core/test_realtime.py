"""Real-time execution decided with a fake clock: each overrun policy, the watchdog, the
recorded lateness/compute signals and summary statistics; hardening reported; one short
real wall-clock run checked for sanity."""

import errno
import gc
import json

import pytest

from cosim.component import NativeComponent, Real
from cosim.master import Execution, System, WallClock
from cosim.master.hardening import Hardening
from cosim.observers import MemoryRecorder

MS = 1_000_000


class FakeTime:
    """A monotonic ns clock that moves only when slept on or worked on."""

    def __init__(self):
        self.ns = 0
        self.sleeps = []

    def now(self):
        return self.ns

    def sleep(self, s):
        self.sleeps.append(s)
        self.ns += round(s * 1e9)


class Worker(NativeComponent):
    """Each step costs ``cost[n]`` ns of (fake) wall time, default 1 ms."""
    type_name = "test_worker"
    variables = [Real("n", "output", 0.0), Real("safe", "output", 0.0)]

    def __init__(self, name, clock, cost):
        super().__init__(name)
        self.clock, self.cost = clock, cost

    def step(self, t, dt):
        self.clock.ns += self.cost.get(int(self.n), 1 * MS)
        self.n += 1

    def enter_safe_state(self):
        self.safe = 1.0


def run(policy="catch-up", watchdog=None, cost=None, stop=0.1):
    """10 steps of 10 ms; step 3 takes 25 ms (the rest 1 ms)."""
    fake = FakeTime()
    clock = WallClock(overrun=policy, max_lateness_s=watchdog, spin_s=0.0,
                      now_ns=fake.now, sleep=fake.sleep)
    s = System()
    s.add("w", Worker("w", fake, {3: 25 * MS} if cost is None else cost))
    ex = Execution(s, base_step=0.01, stop=stop, clock=clock)
    rec = MemoryRecorder(["master.*", "w.n"])
    ex.add_observer(rec)
    return ex.run(), rec.frame().set_index("time"), fake, s.component("w")


def test_catch_up_runs_late_steps_back_to_back_until_on_time():
    r, df, fake, _ = run("catch-up")
    assert r.status == "completed" and r.steps == 10
    # step 4 due at 40 ms starts when step 3 ends (55 ms), step 5 (due 50) at 56 ms,
    # step 6 waits for its deadline (60 ms) again
    late = [round(v * 1e3, 9) for v in df["master.lateness"].iloc[1:]]
    assert late == [0, 0, 0, 0, 15, 6, 0, 0, 0, 0]
    compute = [round(v * 1e3, 9) for v in df["master.compute"].iloc[1:]]
    assert compute == [1, 1, 1, 25, 1, 1, 1, 1, 1, 1]
    assert list(df["master.overruns"].iloc[1:]) == [0, 0, 0, 0, 1, 2, 2, 2, 2, 2]
    assert (df["master.lag"] == 0).all()
    assert fake.ns == 91 * MS                        # step 9 started on time at 90 ms
    rt = r.realtime
    assert rt["missed_deadlines"] == r.overruns == 2 and rt["skipped_deadlines"] == 0
    assert rt["lateness_s"]["max"] == pytest.approx(0.015)
    assert rt["lateness_s"]["p50"] == 0.0
    assert rt["compute_s"]["max"] == pytest.approx(0.025)
    assert rt["missed_fraction"] == pytest.approx(0.2)
    assert rt["tolerance_s"] == pytest.approx(0.001)  # default: 10 % of the 10 ms period


def test_skip_drops_the_missed_deadlines_and_lags_by_whole_steps():
    r, df, fake, _ = run("skip")
    assert r.status == "completed" and r.steps == 10
    # step 4: 15 ms late at 55 ms -> deadlines 40 and 50 dropped, it starts at 60 ms;
    # every later step is due 20 ms after its original deadline
    late = [round(v * 1e3, 9) for v in df["master.lateness"].iloc[1:]]
    assert late == [0, 0, 0, 0, 15, 0, 0, 0, 0, 0]
    assert list(df["master.lag"].iloc[1:]) == pytest.approx([0] * 4 + [0.02] * 6)
    assert list(df["master.overruns"].iloc[1:]) == [0, 0, 0, 0] + [1] * 6
    assert fake.ns == 111 * MS                       # step 9 started at 90 + 20 ms
    rt = r.realtime
    assert (rt["missed_deadlines"], rt["skipped_deadlines"]) == (1, 2)
    assert rt["lag_s"] == pytest.approx(0.02)
    assert list(df["w.n"]) == list(range(11))        # no simulation step was dropped


def test_abort_stops_in_the_safe_state_at_the_late_step():
    r, df, _, w = run("abort")
    assert (r.status, r.exit_code) == ("safe_stop", 5)
    assert r.steps == 4 and r.t_end == pytest.approx(0.04)
    assert [(f["source"], f["kind"], f["t"]) for f in r.faults] == [("master", "overrun", 0.04)]
    assert "15.000 ms late" in r.faults[0]["message"]
    assert w.safe == 1.0
    assert df.index[-1] == pytest.approx(0.04)


def test_a_late_step_within_tolerance_is_no_overrun():
    r, df, _, _ = run("abort", cost={3: 10 * MS + MS // 2})   # 0.5 ms late < 1 ms
    assert r.status == "completed" and r.overruns == 0
    assert df["master.lateness"].max() == pytest.approx(0.0005)


@pytest.mark.parametrize("policy", ["catch-up", "skip"])
def test_watchdog_stops_whatever_the_policy(policy):
    r, _, _, w = run(policy, watchdog=0.010)          # step 4 is 15 ms late
    assert (r.status, r.exit_code) == ("safe_stop", 5)
    assert r.steps == 4 and "watchdog" in r.error and w.safe == 1.0
    assert r.faults[0]["kind"] == "overrun" and r.faults[0]["source"] == "master"


def test_watchdog_quiet_below_its_limit():
    r, _, _, _ = run("catch-up", watchdog=0.020)
    assert r.status == "completed" and r.overruns == 2


@pytest.mark.parametrize("policy,late_ms,end_ms", [("catch-up", 2, 91), ("skip", 2, 101)])
def test_a_late_wake_up_is_a_missed_deadline(policy, late_ms, end_ms):
    """The OS wakes the master 2 ms late before step 5: missed; skip then drops deadline 5."""
    fake = FakeTime()
    sleep = fake.sleep

    def oversleep(s):
        sleep(s)
        if len(fake.sleeps) == 5:
            fake.ns += late_ms * MS

    clock = WallClock(overrun=policy, spin_s=0.0, now_ns=fake.now, sleep=oversleep)
    s = System()
    s.add("w", Worker("w", fake, {}))
    r = Execution(s, base_step=0.01, stop=0.1, clock=clock).run()
    assert r.status == "completed" and r.overruns == 1
    assert clock.lateness[5] == pytest.approx(late_ms / 1e3)
    assert fake.ns == end_ms * MS
    assert r.realtime["lag_s"] == pytest.approx(0.01 if policy == "skip" else 0.0)


def test_sleep_then_spin_to_the_deadline():
    fake = FakeTime()

    def ticking():                    # every reading of the clock costs 1 us
        fake.ns += 1000
        return fake.ns

    clock = WallClock(now_ns=ticking, sleep=fake.sleep)   # spin 0.5 ms
    clock.start(0, 10 * MS)                           # wall 1 us = simulation 0
    clock.wait_until(10 * MS)                         # due at 10.001 ms, asked at 2 us
    assert fake.sleeps == [pytest.approx((10 * MS - 1000 - 500_000) / 1e9)]
    assert 10 * MS + 1000 <= fake.ns <= 10 * MS + 2000   # left the spin at the deadline
    clock.step_done()
    assert 0 <= clock.lateness[0] <= 1e-6


def test_speed_scales_the_period():
    fake = FakeTime()
    clock = WallClock(speed=2.0, spin_s=0.0, now_ns=fake.now, sleep=fake.sleep)
    s = System()
    s.add("w", Worker("w", fake, {}))
    r = Execution(s, base_step=0.01, stop=0.1, clock=clock).run()
    assert r.status == "completed" and fake.ns == 46 * MS   # step 9 at 45 ms, 1 ms work
    assert r.realtime["period_s"] == pytest.approx(0.005)


def test_master_name_is_reserved_in_a_real_time_run():
    from cosim.errors import UserError
    s = System()
    s.add("master", Worker("master", FakeTime(), {}))
    with pytest.raises(UserError, match="reserved"):
        Execution(s, base_step=0.01, stop=0.1, clock=WallClock())


def test_offline_run_has_no_master_signals():
    s = System()
    s.add("w", Worker("w", FakeTime(), {}))
    r = Execution(s, base_step=0.01, stop=0.1).run()
    assert "master" not in s.entries and r.realtime is None and "realtime" not in r.as_dict()


# --- hardening --------------------------------------------------------------------------

class GcProbe(NativeComponent):
    type_name = "test_gc_probe"
    variables = [Real("gc_on", "output", 1.0)]

    def step(self, t, dt):
        self.gc_on = float(gc.isenabled())


def test_freeze_gc_during_the_loop_only():
    assert gc.isenabled()
    s = System()
    s.add("p", GcProbe("p"))
    clock = WallClock(speed=50.0, hardening=Hardening(freeze_gc=True))
    r = Execution(s, base_step=0.01, stop=0.1, clock=clock).run()
    assert s.component("p").gc_on == 0.0 and gc.isenabled()
    assert r.realtime["hardening"] == [{"item": "freeze_gc", "requested": "gc.freeze + gc.disable",
                                        "applied": True, "reason": None}]


def test_refusals_are_reported_with_the_reason(monkeypatch, caplog):
    import os

    def refuse(*a):
        raise PermissionError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    h = Hardening(priority=80, cpus=[100_000])
    s = System()
    s.add("p", GcProbe("p"))
    r = Execution(s, base_step=0.01, stop=0.05, clock=WallClock(speed=50.0, hardening=h)).run()
    sched, cpus = r.realtime["hardening"]
    assert sched["item"] == "scheduler" and not sched["applied"]
    assert sched["reason"].startswith("EPERM") and "CAP_SYS_NICE" in sched["reason"]
    assert cpus["item"] == "cpus" and not cpus["applied"] and cpus["reason"].startswith("EINVAL")
    assert any("scheduler fifo 80 refused" in w for w in r.warnings)
    assert "refused (EPERM" in caplog.text
    assert os.sched_getaffinity(0) and r.status == "completed"


def test_lock_memory_is_applied_or_refused_and_undone():
    h = Hardening(lock_memory=True)
    (o,) = h.apply()
    try:
        assert o.applied or (o.reason and o.reason.split(":")[0] in ("EPERM", "ENOMEM"))
    finally:
        h.restore()
    assert h._undo == []


# --- a real wall-clock run ----------------------------------------------------------------

def test_short_real_time_run_records_lateness(tmp_path):
    from cosim.cli import main
    from cosim.observers import read_recording
    sc = tmp_path / "rt.yaml"
    sc.write_text("stop: 1.0\nbase_step: 0.01\n"
                  "realtime: {overrun: catch-up, watchdog: 5.0}\n"
                  "components:\n  g: {type: sine, parameters: {amplitude: 1.0, period: 1.0}}\n")
    assert main(["run", str(sc), "-o", str(tmp_path / "out"), "--no-plot", "--json"]) == 0
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    rt = s["realtime"]
    assert rt["steps"] == 100 and 0 <= rt["missed_deadlines"] <= 100
    late = rt["lateness_s"]
    assert 0 <= late["p50"] <= late["p99"] <= late["max"] < 5.0
    assert 0 < rt["compute_s"]["p50"] < 0.01
    assert s["wall_time"] >= 0.99
    df = read_recording(tmp_path / "out")
    assert {"master.lateness", "master.compute", "master.overruns", "master.lag"} <= set(df)
    assert len(df) == 101 and (df["master.lateness"] >= 0).all()
    assert df["master.lateness"].iloc[1:].max() == pytest.approx(late["max"])
    meta = json.loads((tmp_path / "out" / "metadata.json").read_text())
    assert meta["realtime"]["steps"] == 100 and meta["units"]["master.lateness"] == "s"


def test_scenario_clock_short_form_full_form_and_cli_overrides(tmp_path):
    from cosim.errors import UserError
    from cosim.scenario import load
    from cosim.scenario.builder import make_clock
    head = "stop: 1.0\nbase_step: 0.01\ncomponents: {g: {type: gain}}\n"

    def clock(extra, overrides=None):
        p = tmp_path / "s.yaml"
        p.write_text(head + extra)
        return make_clock(load(p)[0], overrides)

    assert clock("") is None
    c = clock("real_time: 2.0\nwatchdog: 0.05\n")
    assert (c.speed, c.max_lateness_ns, c.policy, c.hardening) == (2.0, 50 * MS, "catch-up", None)
    c = clock("realtime: {overrun: skip, watchdog: 0.5, freeze_gc: true, cpus: [0]}\n",
              {"overrun": "abort"})
    assert (c.policy, c.max_lateness_ns) == ("abort", 500 * MS)
    assert (c.hardening.freeze_gc, c.hardening.cpus, c.hardening.priority) == (True, [0], None)
    assert clock("", {"speed": 1.0}).speed == 1.0          # --real-time on an offline scenario
    with pytest.raises(UserError, match="--priority"):
        clock("", {"priority": 200})


def test_cli_real_time_options_turn_it_on_and_are_reported(tmp_path, capsys):
    from cosim.cli import main
    sc = tmp_path / "off.yaml"
    sc.write_text("stop: 1.0\nbase_step: 0.01\ncomponents: {g: {type: gain}}\n")
    out = tmp_path / "o"
    assert main(["run", str(sc), "-o", str(out), "--real-time", "20", "--freeze-gc",
                 "--overrun", "skip", "--watchdog", "5"]) == 0
    text = capsys.readouterr().out
    assert "policy skip" in text and "hardening freeze_gc gc.freeze + gc.disable: applied" in text
    rt = json.loads((out / "summary.json").read_text())["realtime"]
    assert (rt["speed"], rt["overrun_policy"], rt["watchdog_s"], rt["steps"]) == (20.0, "skip", 5.0, 100)
    assert rt["period_s"] == pytest.approx(0.0005) and gc.isenabled()
