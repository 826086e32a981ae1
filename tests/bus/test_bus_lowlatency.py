"""cosim's default sessions use Zenoh's low-latency transport and still talk to stock ones."""

import json

import zenoh

from bus_helpers import wait_for
from cosim.bus.session import LOW_LATENCY_ENV, loopback_endpoint, make_config, open_session


def _flag(cfg):
    return json.loads(cfg.get_json("transport/unicast/lowlatency"))


def test_default_on_env_off_config_file_untouched(tmp_path, monkeypatch):
    assert _flag(make_config()) is True
    assert json.loads(make_config().get_json("transport/unicast/qos/enabled")) is False
    monkeypatch.setenv(LOW_LATENCY_ENV, "0")
    assert _flag(make_config()) is False
    monkeypatch.delenv(LOW_LATENCY_ENV)
    f = tmp_path / "z.json5"
    f.write_text('{mode: "peer", listen: {endpoints: ["tcp/127.0.0.1:0"]}, '
                 'scouting: {multicast: {enabled: false}}}')
    assert _flag(make_config(config_file=str(f))) is False


def _stock(**entries):
    cfg = zenoh.Config()
    for k, v in {"scouting/multicast/enabled": False, "scouting/gossip/enabled": False,
                 **entries}.items():
        cfg.insert_json5(k, json.dumps(v))
    return cfg


def test_low_latency_and_stock_sessions_exchange_both_ways():
    ep = loopback_endpoint()
    fast = open_session(listen=[ep])
    stock = open_session(_stock(mode="client", **{"connect/endpoints": [ep]}))
    try:
        got = {"fast": [], "stock": []}
        fast.declare_subscriber("t/a", lambda s: got["fast"].append(s.payload.to_bytes()))
        stock.declare_subscriber("t/b", lambda s: got["stock"].append(s.payload.to_bytes()))

        def exchanged():
            stock.put("t/a", b"to fast")
            fast.put("t/b", b"to stock")
            return got["fast"] and got["stock"]
        assert wait_for(exchanged, timeout=10.0, interval=0.1)
        assert got["fast"][0] == b"to fast" and got["stock"][0] == b"to stock"
    finally:
        stock.close()
        fast.close()
