"""Bus benchmark: raw Zenoh ping-pong, cosim remote step RTT, rig loop with remote components.

All processes run with the same CPU affinity (set here, inherited by every child):

    python tools/bench/bus.py                    # all on CPU 0 (processes share a core)
    python tools/bench/bus.py --cpus 0,1         # both cores
    python tools/bench/bus.py --cpus all         # unpinned
    python tools/bench/bus.py --json-out bench_bus.json
    python tools/bench/bus.py --repeat 5 --sim-time 2     # rig runs per path, fastest kept

Printed as JSON, each measured for the old path and the new one side by side in
this run ("stock": Zenoh's default unicast transport, COSIM_ZENOH_LOWLATENCY=0, and
the generic master loops; "new": cosim's default low-latency transport and the
compiled steppers): RTT median/p99 (us) for raw Zenoh pub/sub ping-pong (pong
answers in its callback; ping blocks in Zenoh's channel, as cosim's master does, or
waits on a Python queue fed by a callback; and query/reply with a declared querier),
cosim remote step RTT (RemoteComponent.do_step of a served gain), the rig loop at
1 kHz in-process (with the physics time of each component, us per step) and with
``--remote`` components served as their own processes (real-time factor, Jacobi and
Gauss-Seidel), and a bus-only chain of four remote gains (the rig's exchanges with
next to no physics). ``physics_share`` is the remote components' in-process physics
time over the remote rig's step time.  ``per_exchange`` (remote step) and
``cpu_us_per_step``/``wakeups_per_step`` (rig runs): CPU time of every thread of the
master and the server processes (/proc schedstat) and their voluntary context
switches (thread wake-ups), per exchange or step - what the bus costs the machine, which
other processes' load inflates far less than the wall time.
"""

from __future__ import annotations

import argparse
import json
import os
import queue
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, ROOT)

PAYLOAD = 60  # bytes, about one STEP of a few inputs


def _stats(samples_ns: list[int]) -> dict:
    s = sorted(samples_ns)
    return {"median_us": round(s[len(s) // 2] / 1e3, 1),
            "p99_us": round(s[int(len(s) * 0.99)] / 1e3, 1),
            "n": len(s)}


def pong(endpoint: str) -> None:
    """Echo every sample on bench/ping to bench/pong, from the callback."""
    import zenoh
    from cosim.bus.session import open_session
    s = open_session(listen=[endpoint])
    pub = s.declare_publisher("bench/pong", express=True,
                              congestion_control=zenoh.CongestionControl.BLOCK)
    s.declare_subscriber("bench/ping", lambda smp: pub.put(smp.payload))
    s.declare_queryable("bench/query", lambda q: q.reply("bench/query", q.payload))
    print("ready", flush=True)
    sys.stdin.read()   # until the parent closes our stdin
    s.close()


def raw_ping_pong(n: int, warmup: int) -> dict:
    import zenoh
    from cosim.bus.session import loopback_endpoint, open_session
    ep = loopback_endpoint()
    proc = subprocess.Popen([sys.executable, __file__, "--pong", ep], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        s = open_session(mode="client", connect=[ep], connect_timeout=10)
        pub = s.declare_publisher("bench/ping", express=True,
                                  congestion_control=zenoh.CongestionControl.BLOCK)
        data = bytes(PAYLOAD)
        out = {}
        sub = s.declare_subscriber("bench/pong")
        time.sleep(0.5)
        out["blocking_channel"] = _loop(lambda: (pub.put(data), sub.recv()), n, warmup)
        sub.undeclare()
        q: queue.SimpleQueue = queue.SimpleQueue()
        sub = s.declare_subscriber("bench/pong", lambda smp: q.put(smp.payload.to_bytes()))
        time.sleep(0.3)
        out["callback_queue"] = _loop(lambda: (pub.put(data), q.get(timeout=5)), n, warmup)
        sub.undeclare()
        querier = s.declare_querier("bench/query", timeout=5)
        out["query_reply"] = _loop(lambda: [r.ok for r in querier.get(payload=data)],
                                   n, warmup)
        querier.undeclare()
        s.close()
        return out
    finally:
        proc.stdin.close()
        proc.wait(10)


def _loop(once, n: int, warmup: int) -> dict:
    for _ in range(warmup):
        once()
    samples = []
    clock = time.perf_counter_ns
    for _ in range(n):
        t0 = clock()
        once()
        samples.append(clock() - t0)
    return _stats(samples)


def _threads_usage(pids) -> tuple[int, int]:
    """(CPU ns, voluntary context switches) summed over every thread of ``pids``
    (Linux /proc; (0, 0) elsewhere): what an exchange costs whatever the load."""
    cpu = switches = 0
    for pid in pids:
        base = f"/proc/{pid}/task"
        try:
            tids = os.listdir(base)
        except OSError:
            continue
        for tid in tids:
            try:
                with open(f"{base}/{tid}/schedstat") as f:
                    cpu += int(f.read().split()[0])
                with open(f"{base}/{tid}/status") as f:
                    for line in f:
                        if line.startswith("voluntary_ctxt_switches"):
                            switches += int(line.split()[1])
            except (OSError, ValueError, IndexError):
                pass
    return cpu, switches


def _usage_per(before: tuple, after: tuple, n: int) -> dict:
    """CPU us and thread wake-ups (voluntary switches) per exchange, by process."""
    out = {}
    for name in before:
        (c0, s0), (c1, s1) = before[name], after[name]
        out[name] = {"cpu_us": round((c1 - c0) / n / 1e3, 1),
                     "wakeups": round((s1 - s0) / n, 2)}
    return out


def remote_step(n: int, warmup: int) -> dict:
    from cosim.bus import spawn_remote
    r = spawn_remote("g", f"bench{os.getpid()}", "gain", parameters={"k": 2.0})
    try:
        r.setup_experiment(0.0)
        r.enter_initialization_mode()
        r.exit_initialization_mode()
        write, read = r.writer(r.description.inputs[0].type, [2]), r.reader(r.description.outputs[0].type, [3])
        k = [0]

        def once():
            k[0] += 1
            write([1.0])
            r.do_step(k[0] * 1e-3, 1e-3)
            read()
        pids = {"master": os.getpid(), "server": r.process.pid}
        for _ in range(warmup):
            once()
        before = {name: _threads_usage([pid]) for name, pid in pids.items()}
        out = _loop(once, n, 0)
        after = {name: _threads_usage([pid]) for name, pid in pids.items()}
        out["per_exchange"] = _usage_per(before, after, n)
        return out
    finally:
        r.free()


RIG_TYPES = {"wave": "wave_sine", "ref": "constant", "winch": "motor_winch",
             "vessel": "heave_vessel", "ring": "force_ring", "observer": "force_observer",
             "ctrl": "force_controller"}
RIG_PARAMS = {"wave": {"amplitude": 0.057, "period": 1.55}, "ref": {"value": 5.0}}


def _run(system, algorithm: str, sim_time: float, compiled: bool, physics=None) -> dict:
    from cosim.master import Execution
    # one step past sim_time: run(until=sim_time) leaves the servers up for the count
    # per-component timing wraps do_step, which a fused run does not call
    ex = Execution(system, algorithm, base_step=0.001, stop=sim_time + 0.001,
                   fused=physics is None)
    ex.compiled = compiled
    if physics is not None:   # time each component's do_step (in-process only)
        for name, e in system.entries.items():
            e.component.do_step = _timed(e.component.do_step, physics, name)
    pids = [os.getpid()] + [e.component.process.pid for e in system.entries.values()
                            if getattr(e.component, "process", None) is not None]
    ex.initialize()
    before = _threads_usage(pids)
    res = ex.run(until=sim_time)
    after = _threads_usage(pids)
    ex.close(res)
    steps = max(res.steps, 1)
    out = {"algorithm": algorithm, "status": res.status, "steps": res.steps,
           "sim_time_s": res.sim_time, "wall_time_s": round(res.wall_time, 3),
           "real_time_factor": round(res.real_time_factor, 2),
           "step_us": round(res.wall_time / steps * 1e6, 1),
           # CPU of the master and every server process (all threads) per step, and
           # their thread wake-ups: what the loop costs the machine, whatever the load
           "cpu_us_per_step": round((after[0] - before[0]) / steps / 1e3, 1),
           "wakeups_per_step": round((after[1] - before[1]) / steps, 2)}
    if physics is not None:
        out["physics_us_per_step"] = {n: round(v / max(res.steps, 1) * 1e6, 1)
                                      for n, v in physics.items()}
    return out


def _timed(do_step, acc: dict, name: str):
    clock = time.perf_counter
    acc[name] = 0.0

    def timed(t, dt):
        t0 = clock()
        do_step(t, dt)
        acc[name] += clock() - t0
    return timed


def rig_loop(remote: list[str], algorithm: str, sim_time: float, compiled: bool = True,
             physics: dict | None = None) -> dict:
    from cosim import registry
    from cosim.bus import spawn_remote
    from cosim.master import System
    from cosim.models.rig import CONNECTIONS, ORDER
    run = f"rig{os.getpid()}{algorithm[0]}{int(compiled)}"
    system = System()
    for name in ORDER:
        t, p = RIG_TYPES[name], RIG_PARAMS.get(name, {})
        comp = spawn_remote(name, run, t, parameters=p) if name in remote \
            else registry.create(t, name, p)
        system.add(name, comp)
    for a, b in CONNECTIONS:
        system.connect(a, b)
    return {"remote": remote, **_run(system, algorithm, sim_time, compiled, physics)}


def bus_only(algorithm: str, sim_time: float, compiled: bool) -> dict:
    """A local sine driving a chain of four remote gains: four exchanges per step."""
    from cosim import registry
    from cosim.bus import spawn_remote
    from cosim.master import System
    run = f"chain{os.getpid()}{algorithm[0]}{int(compiled)}"
    system = System()
    system.add("wave", registry.create("wave_sine", "wave", RIG_PARAMS["wave"]))
    src = "wave.z"
    for i in range(4):
        system.add(f"g{i}", spawn_remote(f"g{i}", run, "gain", parameters={"k": 0.5}))
        system.connect(src, f"g{i}.u")
        src = f"g{i}.y"
    return _run(system, algorithm, sim_time, compiled)


#: name: (environment of the master and its spawned servers, compiled steppers)
PATHS = {"stock": ({"COSIM_ZENOH_LOWLATENCY": "0"}, False),
         "new": ({"COSIM_ZENOH_LOWLATENCY": "1"}, True)}


def side_by_side(measure, repeat: int = 1) -> dict:
    """``measure(compiled)`` with each path's environment (children inherit it), the
    paths interleaved ``repeat`` times; for runs, the fastest is kept and the
    real-time factors of all are listed (the machine may be shared)."""
    runs: dict = {name: [] for name in PATHS}
    names = {k for env, _ in PATHS.values() for k in env}
    saved = {k: os.environ.get(k) for k in names}
    try:
        for _ in range(repeat):
            for name, (env, compiled) in PATHS.items():
                os.environ.update(env)
                runs[name].append(measure(compiled))
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    if repeat == 1:
        return {name: r[0] for name, r in runs.items()}
    return {name: {**min(r, key=lambda x: x["step_us"]),
                   "runs_real_time_factor": [x["real_time_factor"] for x in r]}
            for name, r in runs.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cpus", default="0", help="CPU list for every process, or 'all' (default 0)")
    ap.add_argument("-n", type=int, default=5000, help="round trips per RTT measurement")
    ap.add_argument("--warmup", type=int, default=500)
    ap.add_argument("--remote", default="winch,vessel,ring,observer",
                    help="rig components served as their own processes")
    ap.add_argument("--sim-time", type=float, default=5.0, help="rig loop simulated seconds")
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs per path of the rig and the bus-only chain (fastest kept)")
    ap.add_argument("--json-out", help="also write the JSON here")
    ap.add_argument("--pong", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.pong:
        pong(a.pong)
        return 0
    if a.cpus != "all":
        os.sched_setaffinity(0, {int(c) for c in a.cpus.split(",")})
    remote = [r for r in a.remote.split(",") if r]
    result = {"cpus": sorted(os.sched_getaffinity(0)), "host_cpus": os.cpu_count(),
              "payload_bytes": PAYLOAD, "load_avg_1min": os.getloadavg()[0],
              "paths": {name: {**env, "compiled_stepper": c}
                        for name, (env, c) in PATHS.items()}}
    result["raw_zenoh_ping_pong"] = side_by_side(lambda c: raw_ping_pong(a.n, a.warmup))
    result["cosim_remote_step"] = side_by_side(lambda c: remote_step(a.n, a.warmup))
    result["remote_over_raw_median"] = {
        path: {k: round(result["cosim_remote_step"][path]["median_us"] / v["median_us"], 2)
               for k, v in result["raw_zenoh_ping_pong"][path].items()} for path in PATHS}
    physics: dict = {}
    result["rig_in_process"] = {
        **side_by_side(lambda c: rig_loop([], "gauss-seidel", a.sim_time, c), a.repeat),
        "timed": rig_loop([], "gauss-seidel", a.sim_time, physics=physics)}
    algs = ("jacobi", "gauss-seidel")
    result["rig_remote"] = {
        alg: side_by_side(lambda c: rig_loop(remote, alg, a.sim_time, c), a.repeat)
        for alg in algs}
    result["bus_only_four_remote_gains"] = {
        alg: side_by_side(lambda c: bus_only(alg, a.sim_time, c), a.repeat) for alg in algs}
    remote_physics = sum(v for n, v in result["rig_in_process"]["timed"]
                         ["physics_us_per_step"].items() if n in remote)
    result["physics_share"] = {
        alg: {path: round(remote_physics / r["step_us"], 2) for path, r in res.items()}
        for alg, res in result["rig_remote"].items()}
    result["remote_physics_us_per_step"] = round(remote_physics, 1)
    result["load_avg_1min_end"] = os.getloadavg()[0]
    emit(result, a.json_out)
    return 0


def emit(result: dict, json_out: str | None) -> None:
    """Print ``result`` as JSON, and write it to ``json_out`` if given."""
    text = json.dumps(result, indent=2)
    print(text)
    if json_out:
        with open(json_out, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    sys.exit(main())
