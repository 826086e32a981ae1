"""Only the master steers: a hostile authenticated client against the shipped ACL example.

The oracle is the gain itself (y = k u, exact in floating point) and the same attack
against the usrpwd-only example, where it must break the run (so the attack is real).
"""

import math
import time

import subprocess

import pytest

from cosim.bus import connect_remote
from cosim.bus import codec
from cosim.bus.codec import CTL, ERROR, OUTPUTS, REPLY, STEP
from cosim.bus.session import make_config, open_session
from cosim.component import ComponentError

from bus_helpers import wait_for
from test_bus_security import CREDENTIALS, _example

RUN, NAME, K = "acl", "g", 2.0
KEYS = [f"cosim/v1/{RUN}/{NAME}/{ch}" for ch in ("in", "out", "ctl", "state", "alive")] + [
    f"cosim/v1/{RUN}/telemetry/{NAME}"]


ATTACKS = ("garbage", "in", "ctl", "out", "state", "tokens")


def _attack(ep: str, master_id: int, seqs: range, attacks=ATTACKS) -> None:
    """What a third identity ("viewer") can try: garbage puts and deletes on every key,
    forged messages with plausible sequence numbers (it can read the master's) on each
    channel, forged liveliness tokens of the server and of the attached master."""
    s = open_session(make_config(mode="client", connect=[ep], user="viewer",
                                 password=CREDENTIALS["viewer"], connect_timeout=15))
    base = f"cosim/v1/{RUN}/{NAME}"
    forged = {"in": lambda seq: codec.encode(STEP, seq, [0.0, 0.1, 99.0]),
              "ctl": lambda seq: codec.encode(CTL, seq, schema=master_id, body={"op": "free"}),
              "out": lambda seq: codec.encode(OUTPUTS, seq, [666.0]),
              "state": lambda seq: codec.encode(ERROR, seq, schema=master_id,
                                                body={"error": "forged"})}
    try:
        if "garbage" in attacks:
            for key in KEYS:
                s.put(key, b"garbage")
                s.delete(key)
        for channel, message in forged.items():
            if channel in attacks:
                for seq in seqs:
                    s.put(f"{base}/{channel}", message(seq))
        if "tokens" in attacks:
            tokens = [s.liveliness().declare_token(f"{base}/alive"),
                      s.liveliness().declare_token(f"{base}/master/{master_id:016x}")]
            time.sleep(0.3)
            for t in tokens:          # a DELETE of the master's token would detach it
                t.undeclare()
        time.sleep(0.5)
    finally:
        s.close()


def _run_under_attack(tmp_path, serve, config, attacks=ATTACKS):
    cfg, ep = _example(tmp_path, config)
    serve(NAME, RUN, "gain", {"k": K}, "--zenoh-config", str(cfg))
    r = connect_remote(NAME, RUN, ep, user="master", password=CREDENTIALS["master"],
                       timeout=2.0)
    got, error = [], None
    try:
        r.setup_experiment(0.0)
        r.enter_initialization_mode()
        r.exit_initialization_mode()
        for k in range(20):
            if k == 5:
                _attack(ep, r._id, range(r._seq - 2, r._seq + 12), attacks)
            u = math.sin(0.7 * k) * 10.0
            r.set_real([2], [u])
            r.do_step(k * 0.1, 0.1)
            got.append((u, r.get_real([3])[0]))
    except ComponentError as e:
        error = e
    finally:
        try:
            r.free()
        except ComponentError as e:
            error = error or e
    return got, error


def test_a_hostile_client_cannot_steer_or_forge_with_the_acl_example(tmp_path, serve):
    got, error = _run_under_attack(tmp_path, serve, "server_acl.json5")
    assert error is None
    assert len(got) == 20 and all(y == K * u for u, y in got)   # bit-identical


@pytest.mark.parametrize("attack", [a for a in ATTACKS if a != "tokens"])
def test_each_attack_breaks_a_server_without_the_acl(tmp_path, serve, attack):
    got, error = _run_under_attack(tmp_path, serve, "server_usrpwd.json5", (attack,))
    assert error is not None or any(y != K * u for u, y in got)


@pytest.mark.parametrize("config, protected", [("server_acl.json5", True),
                                               ("server_usrpwd.json5", False)])
def test_a_forged_master_token_cannot_hide_the_masters_loss(tmp_path, serve, config, protected):
    """The server watches the attached master's liveliness token: a third identity holding
    a token on the same key would keep a vanished master "alive" (no safe state)."""
    from cosim.bus.remote import RemoteComponent
    cfg, ep = _example(tmp_path, config)
    proc, _ = serve(NAME, RUN, "gain", {"k": K}, "--once", "--zenoh-config", str(cfg))
    master = open_session(make_config(mode="client", connect=[ep], user="master",
                                      password=CREDENTIALS["master"], connect_timeout=15))
    hostile = open_session(make_config(mode="client", connect=[ep], user="viewer",
                                       password=CREDENTIALS["viewer"], connect_timeout=15))
    try:
        r = RemoteComponent(NAME, master, RUN, timeout=2.0)
        token = hostile.liveliness().declare_token(f"cosim/v1/{RUN}/{NAME}/master/{r._id:016x}")
        time.sleep(0.5)
        master.close()            # the master vanishes without a word (as if killed)
        try:
            proc.wait(10 if protected else 3)   # --once: the server exits after safe state
        except subprocess.TimeoutExpired:
            pass
        assert (proc.poll() is not None) == protected
        token.undeclare()
    finally:
        hostile.close()
        if not master.is_closed():
            master.close()


def test_the_acl_gives_each_key_family_its_one_writer(tmp_path, serve):
    """What passes the server's ingress reaches a witness subscribed to everything: the
    e-stop from any operator, a device's keys from its bridge identity only, command keys
    from the master only."""
    cfg, ep = _example(tmp_path, "server_acl.json5")
    serve(NAME, RUN, "gain", {"k": K}, "--zenoh-config", str(cfg))
    sessions = {}
    seen = []
    try:
        for user in ("master", "viewer", "device-winch"):
            sessions[user] = open_session(make_config(mode="client", connect=[ep], user=user,
                                                      password=CREDENTIALS[user],
                                                      connect_timeout=15))
        sessions["master"].declare_subscriber(
            f"cosim/v1/{RUN}/**", lambda s: seen.append(str(s.key_expr)))
        time.sleep(0.5)
        tries = {"viewer": ["estop", "device/winch/sample", f"{NAME}/in", f"{NAME}/out"],
                 "device-winch": ["device/winch/sample", "device/crane/sample", f"{NAME}/ctl",
                                  f"{NAME}/state", "estop"]}
        for user, keys in tries.items():
            for key in keys:
                sessions[user].put(f"cosim/v1/{RUN}/{key}", user.encode())
        assert wait_for(lambda: len(seen) >= 2, timeout=10.0)
        time.sleep(0.5)      # anything let through would have come in the same order
        assert sorted(seen) == sorted([f"cosim/v1/{RUN}/estop",                 # viewer
                                       f"cosim/v1/{RUN}/device/winch/sample"])   # its bridge
    finally:
        for s in sessions.values():
            s.close()
