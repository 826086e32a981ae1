"""``proxy:`` in a scenario: located errors, the device's variables checked against the
connections (names, units) when the scenario is built."""

import pytest

from cosim.errors import UserError
from cosim.scenario import build, parse

from hil_helpers import ROOT

BASE = """\
stop: 1.0
base_step: 0.002
real_time: true
components:
  src: {{type: constant, parameters: {{value: 1.0}}}}
  rig:
    proxy: {proxy}
connections:
  - {conn}
"""


def make(tmp_path, proxy, conn="src.y -> rig.u"):
    text = BASE.format(proxy=proxy, conn=conn)
    path = tmp_path / "s.yaml"
    path.write_text(text)
    sc, src = parse(text, path)
    return build(sc, src, run_id="t1")


RIG = str(ROOT / "devices" / "case1_rig.yaml")


@pytest.mark.parametrize("proxy,where,text", [
    ("{device: rig, colour: red, endpoint: tcp/127.0.0.1:1}", "components.rig.proxy",
     "unknown key(s) colour"),
    ("{device: rig}", "components.rig.proxy", "exactly one of endpoint"),
    ("{device: rig, bridge: nope.yaml}", "components.rig.proxy.bridge", "not found"),
    ("{device: 'a/b', bridge: x.yaml}", "components.rig.proxy.device", "must match"),
    ("{device: rig, bridge: x.yaml, stale_after: 0}", "components.rig.proxy.stale_after", "> 0"),
    ("{device: rig, bridge: x.yaml, sample: cubic}", "components.rig.proxy.sample", "hold"),
    ("{device: rig, bridge: x.yaml, on_fault: ignore}", "components.rig.proxy.on_fault",
     "abort or degraded"),
    ("{device: rig, bridge: x.yaml, safe: {u: .nan}}", "components.rig.proxy.safe.u", "finite"),
])
def test_bad_proxy_specs_are_located(tmp_path, proxy, where, text):
    with pytest.raises(UserError) as e:
        make(tmp_path, proxy)
    assert e.value.where.endswith(where) and "s.yaml:7" in e.value.where, e.value
    assert text in e.value.message


def test_proxy_takes_no_type(tmp_path):
    with pytest.raises(UserError, match="takes no type"):
        make(tmp_path, "{device: rig, bridge: x.yaml}\n    type: gain")


@pytest.mark.parametrize("conn,text", [
    ("src.y -> rig.uu", "has no variable 'uu' (did you mean u?)"),
    ("rig.f_meas -> src.value", "is parameter"),
])
def test_connections_are_checked_against_the_devices_variables(tmp_path, conn, text):
    with pytest.raises(UserError) as e:
        make(tmp_path, f"{{device: rig, bridge: {RIG}}}", conn)
    assert e.value.where.endswith("connections[0]") and text in e.value.message, e.value


def test_units_are_checked_against_the_devices(tmp_path):
    text = BASE.format(proxy=f"{{device: rig, bridge: {RIG}}}", conn="rig.f_meas -> g.u") \
        + "  - src.y -> rig.u\n"
    text = text.replace("  rig:\n", "  g: {type: force_controller}\n  rig:\n").replace(
        "- rig.f_meas -> g.u", "- rig.speed -> g.f_fb")
    path = tmp_path / "s.yaml"
    path.write_text(text)
    sc, src = parse(text, path)
    with pytest.raises(UserError) as e:
        build(sc, src, run_id="t2")
    assert e.value.where.endswith("connections[0]") and "rpm" in e.value.message, e.value


def test_a_proxy_needs_a_real_time_run(tmp_path):
    text = BASE.format(proxy=f"{{device: rig, bridge: {RIG}}}", conn="src.y -> rig.u")
    text = text.replace("real_time: true\n", "")
    path = tmp_path / "s.yaml"
    path.write_text(text)
    sc, src = parse(text, path)
    with pytest.raises(UserError) as e:
        build(sc, src, run_id="t3")
    assert e.value.where.endswith("s.yaml:6: components.rig.proxy")
    assert "real_time: true" in e.value.message


def test_no_bus_at_the_endpoint_is_a_located_error(tmp_path):
    from cosim.bus.session import free_port
    with pytest.raises(UserError) as e:
        make(tmp_path, f"{{device: rig, endpoint: tcp/127.0.0.1:{free_port()}, "
                       "connect_timeout: 1}")
    assert e.value.where.endswith("components.rig.proxy.endpoint")
    assert "cannot reach the bus" in e.value.message


def test_no_such_device_on_the_bus_is_a_located_error(tmp_path):
    from cosim.bus.session import loopback_endpoint, open_session
    ep = loopback_endpoint()
    s = open_session(listen=[ep])         # a bus with no device on it
    try:
        with pytest.raises(UserError) as e:
            make(tmp_path, f"{{device: winch9, endpoint: {ep}, connect_timeout: 1}}")
    finally:
        s.close()
    assert e.value.where.endswith("components.rig.proxy")
    assert "no device 'winch9' in run 't1' answered" in e.value.message
