"""The page in a real headless browser (Debian chromium through playwright): the live run,
the e-stop, access by token, replay, and the update latency."""

import json
import math
import time
import urllib.error
import urllib.request

import pytest

from browser import doc_value
from cosim.bus.session import free_port, loopback_endpoint, open_session
from cosim.observers import read_recording
from ui_helpers import SCENARIO, cosim, read_line_with, url_of, wait_for, wait_page


def ref_z(t):
    """The scenario's reference: 2 sin(2 pi t / 2)."""
    return 2.0 * math.sin(math.pi * t)


def newest_time(page):
    t = doc_value(page, "telemetry", "data")["time"]
    return t[-1] if len(t) else None


def test_live_run_plots_update_and_the_estop_stops_it_safe(page, tmp_path):
    out = tmp_path / "out"
    port = free_port()
    proc = cosim("run", str(SCENARIO), "--real-time", "--ui", "--ui-listen",
                 f"127.0.0.1:{port}", "-o", str(out), "--no-plot", "--ui-linger", "10")
    try:
        url = url_of(proc)
        assert url == f"http://127.0.0.1:{port}/"       # loopback: no token needed
        response = page.goto(url)
        assert response.status == 200
        wait_page(page)
        scripts = page.evaluate("Array.from(document.scripts).map(s => s.src).filter(s => s)")
        assert scripts and all(s.startswith(f"http://127.0.0.1:{port}/static/") for s in scripts)
        page.wait_for_function("(window.cosim_updates || 0) >= 3")
        t1 = newest_time(page)
        page.wait_for_function(f"(() => {{ const t = Bokeh.documents[0].get_model_by_name("
                               f"'telemetry').data.time; return t[t.length - 1] > {t1 + 0.5};"
                               f" }})()")
        data = doc_value(page, "telemetry", "data")
        assert len(data["time"]) >= 5
        for t, z, y, e in zip(data["time"], data["ref.z"], data["gain.y"],
                              data["gain.y - ref.z"]):
            assert z == pytest.approx(ref_z(t), abs=1e-9)
            assert y == pytest.approx(1.5 * z, abs=1e-12) and e == pytest.approx(0.5 * z,
                                                                                abs=1e-12)
        assert "RUNNING" in doc_value(page, "status")
        assert "sim time" in doc_value(page, "state")
        page.get_by_role("button", name="E-STOP").click()
        page.wait_for_function("Bokeh.documents[0].get_model_by_name('status').text"
                               ".includes('SAFE STOP, exit 5')", timeout=60000)
        # the fault and the end status are two events: each reaches the page in its own update
        page.wait_for_function("Bokeh.documents[0].get_model_by_name('faults').text"
                               ".includes('e-stop')", timeout=30000)
        assert doc_value(page, "estop", "label") == "E-STOP SENT"
        page.screenshot(path=str(tmp_path / "stopped.png"))
        assert proc.wait(90) == 5
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    faults = [json.loads(x) for x in (out / "faults.jsonl").read_text().splitlines()]
    assert [(f["source"], f["kind"], f["action"]) for f in faults] == [("estop", "estop", "stop")]
    assert "cosim ui" in faults[0]["message"]
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["status"], summary["exit_code"]) == ("safe_stop", 5)
    rec = read_recording(out)
    assert 0.5 < rec["time"].iloc[-1] < 29.0                # stopped early, recorded to then
    assert rec["time"].iloc[-1] >= faults[0]["t"] - 0.011


def test_cosim_ui_in_its_own_process_shows_a_run_and_its_estop_stops_it(page, tmp_path):
    """The operator's setup: cosim run --telemetry in one process, cosim ui --connect in
    another, the page's e-stop over the bus."""
    endpoint = loopback_endpoint()
    run = cosim("run", str(SCENARIO), "--real-time", "--run-id", "lab1", "--telemetry",
                endpoint, "-o", str(tmp_path / "out"), "--no-plot")
    ui = None
    try:
        assert "run lab1, telemetry on" in read_line_with(run, "telemetry on", 60)
        ui = cosim("ui", "lab1", "--connect", endpoint, "--scenario", str(SCENARIO),
                   "--listen", f"127.0.0.1:{free_port()}", "--duration", "300")
        assert page.goto(url_of(ui)).status == 200
        wait_page(page)
        page.wait_for_function("(window.cosim_updates || 0) >= 3")
        assert "RUNNING" in doc_value(page, "status")
        page.get_by_role("button", name="E-STOP").click()
        assert run.wait(60) == 5
        page.wait_for_function("Bokeh.documents[0].get_model_by_name('status').text"
                               ".includes('SAFE STOP, exit 5')")
    finally:
        for p in (run, ui):
            if p is not None and p.poll() is None:
                p.terminate()
                p.wait(30)
    assert ui.returncode == 0                                 # SIGTERM ends it cleanly
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert (summary["status"], summary["run_id"]) == ("safe_stop", "lab1")
    assert summary["faults"][0]["source"] == "estop"


def pull_without_page(url, token):
    """Open a session on the websocket with bokeh.client (no page request: unsigned), on a
    thread of its own (it runs an event loop; playwright's runs in this one)."""
    import threading
    out = []

    def pull():
        import asyncio
        asyncio.set_event_loop(asyncio.new_event_loop())
        from bokeh.client import pull_session
        try:
            with pull_session(url=url, arguments={"token": token}):
                out.append("opened")
        except OSError as e:                        # "Invalid token signature" -> HTTP 500
            out.append("refused" if "HTTP-Error" in str(e) else f"other: {e}")
    t = threading.Thread(target=pull)
    t.start()
    t.join(60)
    return out[0] if out else "no answer"


def test_without_the_token_the_page_is_refused_and_no_estop_can_be_sent(page, bokeh):
    from cosim.ui.layout import Panel
    from cosim.ui.live import LivePage
    endpoint = loopback_endpoint()
    session = open_session(listen=[endpoint])
    estops = []
    sub = session.declare_subscriber("cosim/v1/tok/estop", lambda s: estops.append(s))
    port = free_port()
    live = LivePage(session, "tok", [Panel(signals=["a.x"])], f"127.0.0.1:{port}",
                    token="s3cret-token").start()
    base = f"http://127.0.0.1:{port}/"
    try:
        assert live.url == base + "?token=s3cret-token"
        for url in (base, base + "?token=wrong", base + "?token="):
            assert page.goto(url).status == 403
            assert page.get_by_role("button", name="E-STOP").count() == 0
            with pytest.raises(urllib.error.HTTPError) as e:
                urllib.request.urlopen(url, timeout=30)
            assert e.value.code == 403 and e.value.url == url       # refused, not redirected
        assert pull_without_page(base, "s3cret-token") == "refused"   # unsigned session
        time.sleep(0.5)
        assert estops == []
        assert page.goto(live.url).status == 200            # the right token: served,
        wait_page(page)
        page.get_by_role("button", name="E-STOP").click()   # and its e-stop goes out
        assert wait_for(lambda: len(estops) >= 1, timeout=30)
    finally:
        live.close()
        sub.undeclare()
        session.close()


def test_off_loopback_a_token_is_required_and_generated(bokeh):
    from cosim.ui.server import UiServer
    s = UiServer(None, "0.0.0.0:8050")
    assert s.token and len(s.token) >= 16 and f"?token={s.token}" in s.url
    assert UiServer(None, "127.0.0.1:8050").token is None
    assert UiServer(None, "127.0.0.1:8050", token="t").token == "t"


def test_replay_slider_moves_the_cursor_and_the_values(page, tmp_path):
    from cosim.scenario import run_scenario
    out = tmp_path / "done"
    run_scenario(SCENARIO, out, until=4.0, plot=False)
    frame = read_recording(out)
    port = free_port()
    proc = cosim("ui", "--replay", str(out), "--listen", f"127.0.0.1:{port}",
                 "--duration", "300")
    try:
        url = url_of(proc)
        assert page.goto(url).status == 200
        wait_page(page)
        assert doc_value(page, "slider", "value") == pytest.approx(0.0)
        assert "COMPLETED" in doc_value(page, "status")
        data = doc_value(page, "recording", "data")
        assert len(data["time"]) == len(frame)
        track = page.locator(".noUi-base").first
        box = track.bounding_box()
        page.mouse.click(box["x"] + 0.75 * box["width"], box["y"] + box["height"] / 2)
        page.wait_for_function("Bokeh.documents[0].get_model_by_name('slider').value > 1.0")
        v = doc_value(page, "slider", "value")
        assert 2.0 < v < 3.9                                 # ~75 % of [0, 4]
        i = int(frame["time"].searchsorted(v))
        t_i, z_i = frame["time"].iloc[i], frame["ref.z"].iloc[i]
        page.wait_for_function(f"Bokeh.documents[0].get_model_by_name('readout').text"
                               f".includes('{t_i:.6g} s')")
        readout = doc_value(page, "readout")
        assert f"{z_i:.6g}" in readout
        spans = [doc_value(page, f"cursor{i}", "location") for i in range(3)]
        assert spans == [pytest.approx(v)] * 3
    finally:
        proc.terminate()
        proc.wait(30)


def test_update_latency_in_the_browser(browser):
    """20 Hz, 6 signals, cosim ui in its own process: the median from a value published
    to it drawn (the page's clock minus the stamp the step wrote). The bound is generous
    (the machine is shared); tools/bench/ui_latency.py gives the real median."""
    import ui_latency
    r = ui_latency.measure(seconds=6.0, rate=20.0, n_signals=6, browser=browser)
    assert r["rows_measured"] >= 0.8 * r["rows_published"]
    assert r["median_ms"] < 1000.0
    assert min(r["latencies_ms"]) > 0.0
    print(f"update latency: median {r['median_ms']:.1f} ms, p90 {r['p90_ms']:.1f} ms over "
          f"{r['rows_measured']} rows")
