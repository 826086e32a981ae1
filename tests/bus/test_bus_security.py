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
    # the server is up and listening (above); now the wrong credentials: refused, said so,
    # and well before the (default, 20 s) connect timeout
    refused = "accepts connections but refused the Zenoh session: wrong user/password"
    t0 = time.monotonic()
    with pytest.raises(RemoteNotFound, match=f"cannot reach the bus at {ep}: .*{refused} "
                                             "for 'master'"):
        connect_remote("g", "auth", ep, user="master", password="wrong")
    assert time.monotonic() - t0 < 15.0
    with pytest.raises(RemoteNotFound, match=f"{refused} or none given"):
        connect_remote("g", "auth", ep, connect_timeout=1.5)   # no credentials at all


def test_an_absent_server_is_told_apart_from_a_refusal():
    ep = loopback_endpoint()   # nothing listens there
    with pytest.raises(RemoteNotFound, match=f"nothing listens at {ep} within 1.5 s") as e:
        connect_remote("g", "auth", ep, user="master", password="x", connect_timeout=1.5)
    assert "refused" not in e.value.message


def test_acl_lets_only_the_master_put_on_command_keys(tmp_path, serve):
    cfg, ep = _example(tmp_path, "server_acl.json5")
    serve("g", "acl", "gain", {"k": 2.0}, "--zenoh-config", str(cfg))
    # the viewer is authenticated and sees the server, but its hello on .../ctl is dropped:
    # said so, within the hello timeout (not the 10 s exchange timeout)
    t0 = time.monotonic()
    with pytest.raises(RemoteNotFound, match="server 'g' in run 'acl' is on the bus but did "
                       "not answer hello within 5 s: the bus's access control probably "
                       "denies identity 'viewer' puts on cosim/v1/acl/g/ctl"):
        connect_remote("g", "acl", ep, user="viewer", password=CREDENTIALS["viewer"])
    assert time.monotonic() - t0 < 9.0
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


def test_an_acl_denied_identity_in_a_scenario_is_a_located_error(tmp_path, serve, capsys,
                                                                monkeypatch):
    from cosim.cli import main
    cfg, ep = _example(tmp_path, "server_acl.json5")
    serve("g", "acl2", "gain", {"k": 2.0}, "--zenoh-config", str(cfg))
    monkeypatch.setenv("VIEWER_PW", CREDENTIALS["viewer"])
    p = tmp_path / "s.yaml"
    p.write_text("stop: 0.1\nbase_step: 0.01\ncomponents:\n  g:\n    type: gain\n"
                 f"    remote: {{name: g, run: acl2, endpoint: '{ep}', user: viewer, "
                 "password_env: VIEWER_PW}\n")
    assert main(["run", str(p), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "s.yaml:" in err and "components.g.remote" in err
    assert "access control probably denies identity 'viewer'" in err
