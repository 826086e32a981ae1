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
