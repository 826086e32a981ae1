"""A Zenoh config file used as is: cosim warns when it would leave loopback or scout by multicast."""

import logging

from bus_helpers import ROOT
from cosim.bus.session import make_config


def test_open_config_file_is_warned_about(tmp_path, caplog):
    f = tmp_path / "open.json5"
    f.write_text('{mode: "peer"}\n')
    with caplog.at_level(logging.WARNING, logger="cosim.bus"):
        make_config(config_file=str(f))
    text = caplog.text
    assert "all interfaces" in text and "multicast scouting is not switched off" in text


def test_shipped_examples_stay_on_loopback_quietly(caplog):
    with caplog.at_level(logging.WARNING, logger="cosim.bus"):
        for name in ("server_usrpwd.json5", "server_acl.json5", "server_tls.json5"):
            make_config(config_file=str(ROOT / "examples" / "zenoh" / name))
    assert caplog.text == ""


def test_the_shipped_client_tls_config_gets_no_false_listen_warning(caplog):
    """A client listens on nothing: no 'all interfaces' warning for client_tls.json5."""
    with caplog.at_level(logging.WARNING, logger="cosim.bus"):
        make_config(config_file=str(ROOT / "examples" / "zenoh" / "client_tls.json5"))
    assert caplog.text == ""


def test_serve_with_a_config_file_prints_where_it_listens(tmp_path, serve):
    from bus_helpers import read_line_with
    from test_bus_security import _example
    cfg, ep = _example(tmp_path, "server_usrpwd.json5")
    proc, _ = serve("g", "ready", "gain", {"k": 2.0}, "--zenoh-config", str(cfg))
    line = read_line_with(proc, "ready on", timeout=30)
    assert f"'g' in run 'ready' ready on {ep} (" in line, line
