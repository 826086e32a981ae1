"""Security on loopback with the shipped examples: usrpwd refusal, ACL on command keys."""

import time

import pytest

from cosim.bus import RemoteLost, RemoteNotFound, connect_remote
from cosim.bus.session import loopback_endpoint, make_config, open_session

from bus_helpers import ROOT

EXAMPLES = ROOT / "examples" / "zenoh"
CREDENTIALS = {l.split(":")[0]: l.split(":")[1] for l in
               (EXAMPLES / "credentials.txt").read_text().split()}


def _example(tmp_path, name):
    """The shipped example config on a free loopback port, dictionary by absolute path."""
    ep = loopback_endpoint()
    text = (EXAMPLES / name).read_text()
    assert "tcp/127.0.0.1:7447" in text
    text = text.replace("tcp/127.0.0.1:7447", ep).replace(
        "examples/zenoh/credentials.txt", str(EXAMPLES / "credentials.txt"))
    path = tmp_path / name
    path.write_text(text)
    return path, ep


def test_wrong_password_is_refused(tmp_path, serve):
    cfg, ep = _example(tmp_path, "server_usrpwd.json5")
    serve("g", "auth", "gain", {"k": 2.0}, "--zenoh-config", str(cfg))
    r = connect_remote("g", "auth", ep, user="master", password=CREDENTIALS["master"])
    try:
        r.setup_experiment(0.0)
        r.enter_initialization_mode()
        r.exit_initialization_mode()
        r.set_real([2], [1.5])
        r.do_step(0.0, 0.1)
        assert r.get_real([3]) == [3.0]
    finally:
        r.free()
    # the server is up and listening (above); now the wrong credentials
    with pytest.raises(RemoteNotFound, match="cannot reach the bus"):
        connect_remote("g", "auth", ep, user="master", password="wrong", connect_timeout=1.5)
    with pytest.raises(RemoteNotFound, match="cannot reach the bus"):
        connect_remote("g", "auth", ep, connect_timeout=1.5)   # no credentials at all


def test_acl_lets_only_the_master_put_on_command_keys(tmp_path, serve):
    cfg, ep = _example(tmp_path, "server_acl.json5")
    serve("g", "acl", "gain", {"k": 2.0}, "--zenoh-config", str(cfg))
    # the viewer is authenticated and sees the server, but its hello on .../ctl is dropped
    t0 = time.monotonic()
    with pytest.raises(RemoteLost, match="no reply from server 'g' in run 'acl' to hello"):
        connect_remote("g", "acl", ep, user="viewer", password=CREDENTIALS["viewer"],
                       timeout=1.0)
    assert time.monotonic() - t0 < 5.0
    r = connect_remote("g", "acl", ep, user="master", password=CREDENTIALS["master"])
    try:
        r.setup_experiment(0.0)
        r.enter_initialization_mode()
        r.exit_initialization_mode()
        # a viewer's raw put on the master's input key does not reach the server either
        viewer = open_session(make_config(mode="client", connect=[ep], user="viewer",
                                          password=CREDENTIALS["viewer"], connect_timeout=3))
        try:
            seen = []
            sub = viewer.declare_subscriber("cosim/v1/acl/g/out", lambda s: seen.append(1))
            time.sleep(0.3)
            viewer.put("cosim/v1/acl/g/in", b"CSIM" + bytes(40))
            time.sleep(0.3)
            assert seen == []   # the server would have answered a bad STEP with an ERROR
            r.set_real([2], [4.0])
            r.do_step(0.0, 0.1)   # and the master's traffic is untouched
            assert r.get_real([3]) == [8.0]
            time.sleep(0.2)
            assert seen   # outputs are readable by the viewer
            sub.undeclare()
        finally:
            viewer.close()
    finally:
        r.free()


def test_mutual_tls_with_the_shipped_configs(tmp_path, serve):
    import shutil
    import subprocess
    if shutil.which("openssl") is None:
        pytest.skip("needs the openssl CLI to make certificates")
    subprocess.run(["sh", str(EXAMPLES / "make_certs.sh"), str(tmp_path / "certs")], check=True,
                   capture_output=True)
    port = loopback_endpoint().rsplit(":", 1)[1]
    configs = {}
    for name in ("server_tls.json5", "client_tls.json5"):
        text = (EXAMPLES / name).read_text().replace("tls/localhost:7448", f"tls/localhost:{port}")
        configs[name] = tmp_path / name
        configs[name].write_text(text.replace('"certs/', f'"{tmp_path}/certs/'))
    serve("g", "tls", "gain", {"k": 2.0}, "--zenoh-config", str(configs["server_tls.json5"]))
    r = connect_remote("g", "tls", config_file=str(configs["client_tls.json5"]))
    try:
        r.setup_experiment(0.0)
        r.enter_initialization_mode()
        r.exit_initialization_mode()
        r.set_real([2], [1.25])
        r.do_step(0.0, 0.1)
        assert r.get_real([3]) == [2.5]
    finally:
        r.free()
    # a client without a certificate is not let in
    plain = tmp_path / "nocert.json5"
    plain.write_text(configs["client_tls.json5"].read_text().replace("enable_mtls: true",
                                                                     "enable_mtls: false")
                     .replace("connect_private_key", "//").replace("connect_certificate", "//"))
    with pytest.raises(RemoteNotFound, match="cannot reach the bus"):
        connect_remote("g", "tls", config_file=str(plain), connect_timeout=2.0)
