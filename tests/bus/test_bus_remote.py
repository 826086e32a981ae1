"""RemoteComponent against cosim serve on loopback: exactness, errors, loss, isolation."""

import os
import signal
import time

import pytest

from bus_helpers import stopped, wait_for
from cosim import registry
from cosim.bus import RemoteLost, RemoteNotFound, codec, connect_remote, keys, spawn_remote
from cosim.bus.session import loopback_endpoint, open_session
from cosim.component import ComponentError



def _init(*comps, start=0.0, stop=10.0):
    for c in comps:
        c.setup_experiment(start, stop)
        c.enter_initialization_mode()
    for c in comps:
        c.exit_initialization_mode()


def test_spawned_remote_matches_in_process_bit_for_bit():
    params = {"amplitude": 0.057, "period": 1.55}
    remote = spawn_remote("wave", "exact1", "wave_sine", parameters=params)
    local = registry.create("wave_sine", "wave", params)
    try:
        assert remote.description.variables == local.description.variables
        _init(remote, local)
        vrs = [v.vr for v in local.description.outputs]
        assert remote.get_real(vrs) == local.get_real(vrs)
        for n in range(300):
            remote.do_step(n * 1e-3, 1e-3)
            local.do_step(n * 1e-3, 1e-3)
            assert remote.get_real(vrs) == local.get_real(vrs)
        state, lstate = remote.get_state(), local.get_state()
        for c in (remote, local):
            c.do_step(5.0, 0.25)
        remote.set_state(state)
        local.set_state(lstate)
        assert remote.get_real(vrs) == local.get_real(vrs)
        # parameters (not on the STEP vector) go through CTL get/set
        remote.set({"amplitude": 0.1})
        assert remote.get("amplitude") == 0.1
        remote.terminate()
    finally:
        remote.free()
    assert remote.process.wait(5) == 0


def test_feed_through_in_init_mode_and_jacobi_overlap():
    a = spawn_remote("g1", "ovl", "gain", parameters={"k": 2.0})
    b = spawn_remote("g2", "ovl", "gain", parameters={"k": -3.0})
    try:
        for c in (a, b):
            c.setup_experiment(0.0)
            c.enter_initialization_mode()
        a.set_real([2], [1.5])   # u
        assert a.get_real([3]) == [3.0]   # y follows u in initialization mode
        for c in (a, b):
            c.exit_initialization_mode()
        a.set_real([2], [4.0])
        b.set_real([2], [4.0])
        a.do_step_begin(0.0, 0.1)
        b.do_step_begin(0.0, 0.1)
        a.do_step_end()
        b.do_step_end()
        assert (a.get_real([3]), b.get_real([3])) == ([8.0], [-12.0])
        with pytest.raises(ComponentError, match="do_step_end without do_step_begin"):
            a.do_step_end()
    finally:
        a.free()
        b.free()


def test_absent_server_is_a_clear_error_within_the_timeout():
    t0 = time.monotonic()
    with pytest.raises(RemoteNotFound, match="cannot reach the bus at tcp/127.0.0.1"):
        connect_remote("x", "absent", loopback_endpoint(), connect_timeout=1.0)
    assert time.monotonic() - t0 < 4.0
    # a bus that is there, but nobody serves the name
    ep = loopback_endpoint()
    host = open_session(listen=[ep])
    try:
        t0 = time.monotonic()
        with pytest.raises(RemoteNotFound, match=r"no server 'x' in run 'absent' on the bus "
                                                 r"within 1 s \(start one with `cosim serve"):
            connect_remote("x", "absent", ep, connect_timeout=1.0)
        assert time.monotonic() - t0 < 4.0
    finally:
        host.close()


def test_spawned_server_that_fails_to_start_reports_why():
    with pytest.raises(RemoteNotFound, match="(?s)exited with status 2.*unknown component type "
                                             "'no_such_type'"):
        spawn_remote("bad", "fail1", "no_such_type")


def test_component_error_on_the_server_names_the_component(serve):
    proc, ep = serve("g", "err1", "gain")
    r = connect_remote("g", "err1", ep)
    try:
        _init(r)
        with pytest.raises(ComponentError, match="component 'g'.*set failed on server.*"):
            r.set_real([999], [1.0])
    finally:
        r.free()


def test_lost_and_duplicated_messages_are_detected(serve):
    proc, ep = serve("g", "seq1", "gain")
    r = connect_remote("g", "seq1", ep)
    try:
        _init(r)
        r.do_step(0.0, 0.1)
        # a stray STEP that repeats an old sequence number (a duplicate)
        r._pub_in.put(codec.encode(codec.STEP, r._seq, (0.1, 0.1, 0.0), 0, 0, r._in_schema))
        with pytest.raises(ComponentError, match=r"sequence error: reply seq \d+ to request"):
            r.do_step(0.1, 0.1)
    finally:
        r._lost = "test"
        r.free()
    # and the server's side: a gap (a lost message) is refused, not absorbed
    proc2, ep2 = serve("h", "seq2", "gain")
    r2 = connect_remote("h", "seq2", ep2)
    try:
        _init(r2)
        r2._seq += 1   # as if the message with this number had been lost
        with pytest.raises(ComponentError, match=r"got seq \d+, expected \d+ \(lost message"):
            r2.do_step(0.0, 0.1)
    finally:
        r2._lost = "test"
        r2.free()


def test_sigkilled_server_is_detected_within_bounded_time(serve):
    proc, ep = serve("w", "kill1", "wave_sine")
    r = connect_remote("w", "kill1", ep, timeout=30.0)
    try:
        _init(r)
        for n in range(50):
            r.do_step(n * 1e-3, 1e-3)
        os.kill(proc.pid, signal.SIGKILL)
        t0 = time.monotonic()
        with pytest.raises(RemoteLost, match="component 'w'.*disappeared"):
            for n in range(50, 10**6):
                r.do_step(n * 1e-3, 1e-3)
        assert time.monotonic() - t0 < 3.0   # liveliness, far below the 30 s step timeout
        assert RemoteLost.exit_code == 4
    finally:
        r.free()


def test_two_runs_on_one_bus_stay_separate(serve):
    ep = loopback_endpoint()
    host = open_session(mode="router", listen=[ep])   # the bus: a router all others connect to
    try:
        serve("c", "runA", "gain", {"k": 2.0}, "--mode", "client", "--connect", ep)
        serve("c", "runB", "gain", {"k": 10.0}, "--mode", "client", "--connect", ep)
        a = connect_remote("c", "runA", ep)
        b = connect_remote("c", "runB", ep)
        seen = []
        sub = host.declare_subscriber(f"{keys.ROOT}/runA/**", lambda s: seen.append(str(s.key_expr)))
        try:
            _init(a, b)
            for n in range(20):
                a.set_real([2], [float(n)])
                b.set_real([2], [float(-n)])
                a.do_step_begin(n * 0.1, 0.1)
                b.do_step_begin(n * 0.1, 0.1)
                a.do_step_end()
                b.do_step_end()
                assert a.get_real([3]) == [2.0 * n] and b.get_real([3]) == [-10.0 * n]
            # a second master for an attached server is refused
            with pytest.raises(ComponentError, match="already attached to master"):
                connect_remote("c", "runA", ep)
            a.do_step(2.0, 0.1)   # the refused master leaving does not detach this one
            assert a.get_real([3]) == [2.0 * 19]
        finally:
            sub.undeclare()
            a.free()
            b.free()
        assert seen and all(k.startswith("cosim/v1/runA/") for k in seen)
    finally:
        host.close()


def test_server_serves_the_next_master_after_free(serve):
    proc, ep = serve("g", "again", "gain", {"k": 3.0})
    for u in (1.0, 2.0):
        r = connect_remote("g", "again", ep)
        try:
            _init(r)
            r.set_real([2], [u])
            r.do_step(0.0, 0.1)
            assert r.get_real([3]) == [3.0 * u]
        finally:
            r.free()
    assert proc.poll() is None


def test_hung_server_times_out_with_remote_lost(serve):
    proc, ep = serve("g", "hung1", "gain")
    r = connect_remote("g", "hung1", ep, timeout=1.0)
    try:
        _init(r)
        r.do_step(0.0, 0.1)
        os.kill(proc.pid, signal.SIGSTOP)   # alive for Zenoh, but never answers
        assert wait_for(lambda: stopped(proc.pid))
        t0 = time.monotonic()
        with pytest.raises(RemoteLost, match=r"component 'g', t = 0.1 s: .*no reply within 1 s"):
            r.do_step(0.1, 0.1)
        assert 0.9 < time.monotonic() - t0 < 2.5
    finally:
        os.kill(proc.pid, signal.SIGCONT)
        r.free()
