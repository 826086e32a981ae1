"""Bad input on the bus CLI is a located exit 2; a server always answers; stale wakes."""

import queue
import time

import pytest

from cosim.bus import RemoteComponent, RemoteLost, codec, keys, remote_from_scenario
from cosim.bus.server import Server
from cosim.bus.session import loopback_endpoint, open_session
from cosim.cli import main
from cosim.component import ComponentError, NativeComponent, Real
from cosim.errors import UserError


def _init(c):
    c.setup_experiment(0.0, 1.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()


@pytest.mark.parametrize("argv, where, text", [
    (["--params-json", "[1]"], "--params-json", "expected a JSON object"),
    (["--param", "k=notanumber"], "component 'a': parameters.k",
     "'k' expects a Real, got 'notanumber'"),
    (["--param", "nosuch=1"], "component 'a': parameters.nosuch", "has no variable 'nosuch'"),
    (["--name", "a/b"], "--name", "component name 'a/b' must match"),
    (["--name", "telemetry"], "--name", "reserved"),
    (["--run", "x y"], "--run", "run id 'x y' must match"),
    (["--listen", "notanendpoint"], "--listen", "Endpoints must be of the form"),
])
def test_serve_bad_input_is_a_located_exit_2(argv, where, text, capsys):
    base = {"--name": "a", "--type": "gain"}
    for k in ("--name",):
        if k in argv:
            base.pop(k)
    args = ["serve", *[x for kv in base.items() for x in kv], *argv]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {where}: ") and text in err, err
    assert ".rs:" not in err and "Traceback" not in err


def test_monitor_bad_input_is_a_located_exit_2(tmp_path, capsys):
    common = ["--listen", "tcp/127.0.0.1:0", "--timeout", "0.1"]
    assert main(["monitor", "bad**key//", *common]) == 2
    err = capsys.readouterr().err
    assert "error: monitor KEYEXPR: not a valid key expression" in err and ".rs:" not in err
    assert main(["monitor", "x", *common, "--csv", str(tmp_path / "no" / "dir.csv")]) == 2
    assert f"error: {tmp_path / 'no' / 'dir.csv'}: cannot write" in capsys.readouterr().err
    assert main(["monitor", "x", "--connect", "notanendpoint", "--timeout", "0.1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --connect: ") and ".rs:" not in err and "Json5Err" not in err
    assert main(["monitor", "x", *common, "--count", "-1"]) == 2
    assert "error: --count: must be >= 0" in capsys.readouterr().err


class Broken(NativeComponent):
    """Its output stops being a number after the first step."""
    type_name = "hardening_broken"
    variables = [Real("u", causality="input"), Real("y", causality="output")]

    def step(self, t, dt):
        self.y = None if t > 0 else self.u


@pytest.fixture
def bus():
    """An in-process server session on loopback and a master session connected to it."""
    ep = loopback_endpoint()
    server_session = open_session(listen=[ep])
    master_session = open_session(mode="client", connect=[ep], listen=[])
    servers = []

    def serve(run, name, factory):
        s = Server(server_session, run, name, factory)
        servers.append(s)
        return s
    yield serve, master_session, ep
    for s in servers:
        s.close()
    master_session.close()
    server_session.close()


def test_an_unexpected_failure_in_a_step_is_answered_not_a_timeout(bus):
    serve, session, _ = bus
    serve("hard1", "b", lambda: Broken("b"))
    r = RemoteComponent("b", session, "hard1", timeout=5.0, connect_timeout=5.0)
    try:
        _init(r)
        r.do_step(0.0, 0.1)
        t0 = time.monotonic()
        with pytest.raises(ComponentError) as e:
            r.do_step(0.1, 0.1)
        assert not isinstance(e.value, RemoteLost), e.value   # an answer, not silence
        assert time.monotonic() - t0 < 2.0 and "step failed on server" in str(e.value)
        r.terminate()          # the server still serves
    finally:
        r.free()


def test_a_ctl_whose_body_is_not_an_object_gets_an_error_reply(bus):
    serve, session, _ = bus
    serve("hard2", "g", lambda: Broken("g"))
    replies = queue.SimpleQueue()
    sub = session.declare_subscriber(keys.component_key("hard2", "g", "state"),
                                     lambda s: replies.put(s.payload.to_bytes()))
    time.sleep(0.3)
    try:
        session.put(keys.component_key("hard2", "g", "ctl"),
                    codec.encode(codec.CTL, 1, schema=7, body=[1, 2]))
        msg = codec.decode(replies.get(timeout=5.0))
        assert msg.kind == codec.ERROR and msg.seq == 1 and msg.schema == 7
        assert "not a JSON object" in msg.json()["error"]
    finally:
        sub.undeclare()


def test_a_stale_wake_does_not_fail_the_next_step(bus):
    from cosim import registry
    serve, session, _ = bus
    serve("hard3", "g", lambda: registry.create("gain", "g", {"k": 2.0}))
    r = RemoteComponent("g", session, "hard3", timeout=5.0, connect_timeout=5.0)
    try:
        _init(r)
        r.set_real([2], [1.5])
        # what the watchdog leaves behind when it fires just as a step's reply comes in
        r._wake()
        r.do_step(0.0, 0.1)
        assert r.get_real([3]) == [3.0]
    finally:
        r.free()


def test_scenario_parameters_for_a_running_server_are_checked_and_located(bus):
    from cosim import registry
    serve, _, ep = bus
    server = serve("hard4", "g", lambda: registry.create("gain", "g", {}))
    spec = {"type": "gain", "remote": {"name": "g", "endpoint": ep, "connect_timeout": 5}}
    for params, where, text in (({"k": "notanumber"}, "parameters.k", "'k' expects a Real"),
                                ({"nosuch": 1}, "parameters.nosuch", "no variable 'nosuch'"),
                                ({"y": 1.0}, "parameters.y", "'y' is output")):
        with pytest.raises(UserError) as e:
            remote_from_scenario("g", {**spec, "parameters": params}, "hard4")
        assert e.value.where == f"components.g.{where}" and text in e.value.message
        # the refused master let go of the server: the next one can attach
        deadline = time.monotonic() + 5
        while server._attached and time.monotonic() < deadline:
            time.sleep(0.02)
        assert not server._attached
    ok = remote_from_scenario("g", {**spec, "parameters": {"k": 3}}, "hard4")
    try:
        assert ok.get("k") == 3.0
    finally:
        ok.free()


def test_a_server_busy_with_another_master_is_a_located_input_error(bus):
    from cosim import registry
    serve, session, ep = bus
    serve("hard5", "g", lambda: registry.create("gain", "g", {}))
    first = RemoteComponent("g", session, "hard5", timeout=5.0, connect_timeout=5.0)
    try:
        spec = {"type": "gain", "remote": {"name": "g", "endpoint": ep, "connect_timeout": 5}}
        with pytest.raises(UserError) as e:
            remote_from_scenario("g", spec, "hard5")
        assert e.value.where == "components.g.remote" and "already attached" in e.value.message
    finally:
        first.free()


def test_telemetry_that_fails_to_start_closes_its_own_session():
    from cosim import registry
    from cosim.bus import TelemetryPublisher
    from cosim.master import Execution, System
    s = System()
    s.add("g", registry.create("gain", "g", {}))
    ex = Execution(s, "gauss-seidel", base_step=0.001, stop=0.01)
    tp = TelemetryPublisher("hard6", ["g.nosuch"])
    ex.add_observer(tp)
    with pytest.raises(UserError):
        ex.run()
    assert tp._session is None     # its session is closed, not left open until exit


def test_a_server_that_cannot_be_started_leaves_no_log_and_no_session(tmp_path, monkeypatch):
    import subprocess
    import tempfile

    from cosim.bus import deploy
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))

    def no_exec(*a, **k):
        raise FileNotFoundError(2, "No such file or directory", "python")
    monkeypatch.setattr(subprocess, "Popen", no_exec)
    users = lambda: deploy._sessions.get(("hub",), [None, None, 0])[2]  # noqa: E731
    before = users()
    with pytest.raises(UserError, match="cannot start a server process"):
        deploy.spawn_remote("g", "hard7", "gain")
    assert not list(tmp_path.glob("cosim-serve-*"))
    assert users() == before      # the shared hub session was released


@pytest.mark.parametrize("remote, key, text", [
    ({"timeout": "abc"}, "timeout", "'timeout' must be a time in seconds > 0, got 'abc'"),
    ({"connect_timeout": -1}, "connect_timeout", "'connect_timeout' must be a time"),
    ({"name": "a/b"}, "name", "component name 'a/b' must match"),
    ({"run": "x*"}, "run", "run id 'x*' must match"),
    ({"endpoint": 7447}, "endpoint", "'endpoint' must be a string, got 7447"),
])
def test_bad_remote_options_are_located_before_connecting(remote, key, text):
    spec = {"type": "gain", "remote": {"name": "g", "endpoint": "tcp/127.0.0.1:1", **remote}}
    t0 = time.monotonic()
    with pytest.raises(UserError) as e:
        remote_from_scenario("g", spec, "hard8")
    assert e.value.where == f"components.g.remote.{key}" and text in e.value.message
    assert time.monotonic() - t0 < 1.0      # no connection attempted (nor a hang)


def test_monitor_warns_about_a_foreign_message_and_keeps_going():
    import subprocess
    import sys

    from bus_helpers import ROOT
    ep = loopback_endpoint()
    mon = subprocess.Popen([sys.executable, "-m", "cosim.cli", "monitor", "hard9", "--listen", ep,
                            "--count", "1", "--timeout", "20"], cwd=ROOT, text=True,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert "listening on" in mon.stderr.readline()
        session = open_session(mode="client", connect=[ep], listen=[])
        try:
            key = keys.telemetry_key("hard9", "g")
            time.sleep(0.5)
            session.put(key, codec.encode(codec.TELEMETRY, 1, [1.0], body=[1, 2]))
            time.sleep(0.3)
            session.put(key, codec.encode(codec.TELEMETRY, 2, [2.0], body={"names": ["y"]}))
            out, err = mon.communicate(timeout=20)
        finally:
            session.close()
    finally:
        if mon.poll() is None:
            mon.kill()
    assert mon.returncode == 0 and "g.y=2" in out
    assert "warning: cosim/v1/hard9/telemetry/g: not a TELEMETRY message" in err
    assert "Traceback" not in err


def test_serve_frees_the_component_it_makes_to_check_the_input(monkeypatch):
    from cosim.bus import server, session
    made = []

    class Probe:
        def free(self):
            made.append("freed")

    monkeypatch.setattr(server, "make_component", lambda *a, **k: made.append("made") or Probe())

    def no_bus(*a, **k):
        raise UserError("no bus in this test")
    monkeypatch.setattr(session, "open_session", no_bus)
    assert main(["serve", "--type", "gain", "--name", "a"]) == 2
    assert made == ["made", "freed"]     # e.g. an FMU instance and its unpacked files
