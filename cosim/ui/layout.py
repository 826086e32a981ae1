"""The operator's page as Bokeh models: the plot panels, run state, device health,
fault log and the e-stop (live), or a time slider (replay). One layout for both.

Columns are the recording's names (``time`` in s, ``component.variable``); an error
panel of a scenario's ``plot:`` draws ``signal - reference`` as the column
``"A - B"``. The model names (``status``, ``state``, ``health``, ``faults``, ``estop``,
``telemetry``/``recording`` (the data source), ``panel<i>``, ``slider``, ``readout``,
``cursor<i>``) are what tests and tools look up in the page's document.
"""

from __future__ import annotations

import html
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

from ..errors import UserError

COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
          "#7f7f7f")
SILENT_S = 2.0           # s without telemetry before the page says so


@dataclass
class Panel:
    """One plot: ``signals`` (columns) or ``error`` = (signal, reference)."""
    title: str = ""
    ylabel: str = ""
    signals: list[str] = field(default_factory=list)
    error: tuple[str, str] | None = None
    labels: dict[str, str] = field(default_factory=dict)

    @property
    def columns(self) -> list[str]:
        return [f"{self.error[0]} - {self.error[1]}"] if self.error else list(self.signals)


def panels_from(plot=None, signals: Sequence[str] | None = None,
                columns: Sequence[str] = ()) -> list[Panel]:
    """``--signal`` choices (one panel), else a scenario's ``plot:`` block, else one panel
    per component of ``columns``."""
    if signals:
        return [Panel(title="signals", signals=list(signals))]
    if plot is not None and plot.panels:
        return [Panel(p.title, p.ylabel, list(p.signals), tuple(p.error) if p.error else None,
                      dict(p.labels)) for p in plot.panels]
    by: dict[str, list[str]] = {}
    for c in columns:
        if c not in ("time", "wall"):
            by.setdefault(c.split(".", 1)[0], []).append(c)
    return [Panel(title=comp, signals=cols) for comp, cols in by.items()]


def source_columns(panels: Sequence[Panel]) -> list[str]:
    """The signal columns the panels read (error panels: both signals)."""
    out: list[str] = []
    for p in panels:
        for c in (p.error if p.error else p.signals):
            if c not in out:
                out.append(c)
    return out


def add_errors(data: dict, panels: Sequence[Panel]) -> dict:
    """``data`` (column lists) with each error panel's ``A - B`` column added."""
    for p in panels:
        if p.error:
            a, b = (data.get(c, []) for c in p.error)
            data[p.columns[0]] = [x - y for x, y in zip(a, b)]
    return data


def figures(source, panels: Sequence[Panel], x_range=None) -> list:
    """One Bokeh figure per panel, lines from ``source``, sharing one x range."""
    from bokeh.models import DataRange1d
    from bokeh.plotting import figure
    x_range = x_range if x_range is not None else DataRange1d()
    figs = []
    for i, p in enumerate(panels):
        f = figure(title=p.title or None, height=220, sizing_mode="stretch_width",
                   x_range=x_range, x_axis_label="time (s)", y_axis_label=p.ylabel or None,
                   tools="pan,xwheel_zoom,box_zoom,reset,save", output_backend="canvas",
                   name=f"panel{i}")
        for j, col in enumerate(p.columns):
            f.line("time", col, source=source, color=COLORS[j % len(COLORS)], line_width=1.5,
                   legend_label=p.labels.get(col, col))
        f.legend.location = "top_left"
        f.legend.click_policy = "hide"
        figs.append(f)
    return figs


def _fmt(v, scale=1.0, unit="", digits=4) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v * scale:.{digits}g}{unit}"


def status_html(state: dict, estop_sent: str | None = None) -> str:
    """The big status line: RUNNING, WAITING, NO TELEMETRY, STOPPING, SAFE STOP, ..."""
    end, faults = state.get("end"), state.get("faults") or []
    stops = [f for f in faults if f.get("action") == "stop"]
    first = stops[0] if stops else {}
    who = [str(first.get(k)) for k in ("source", "kind")]
    why = (f"{': '.join(dict.fromkeys(who))}: {first.get('message')}" if stops else "")
    if end:
        status = end.get("status", "?")
        word, color = {"completed": ("COMPLETED", "#2ca02c"), "safe_stop": ("SAFE STOP", "#d62728"),
                       "lost": ("LOST (SAFE STATE)", "#d62728"),
                       "interrupted": ("INTERRUPTED (SAFE STATE)", "#ff7f0e")}.get(
                           status, (f"{status.upper()} (SAFE STATE)", "#d62728"))
        why = why or (end.get("error") or "")
        text = f"{word}, exit {end.get('exit_code')}"
    elif stops:
        text, color = "STOPPING", "#d62728"
    elif state.get("silent") is None:
        text, color = "WAITING FOR TELEMETRY", "#7f7f7f"
    elif state["silent"] > SILENT_S:
        text, color = f"NO TELEMETRY FOR {state['silent']:.1f} s", "#ff7f0e"
    else:
        text, color = "RUNNING", "#2ca02c"
    sent = (f"<div style='font-size:14px'>e-stop sent {html.escape(estop_sent)}</div>"
            if estop_sent else "")
    detail = f"<div style='font-size:14px'>{html.escape(why)}</div>" if why else ""
    return (f"<div style='font-size:28px;font-weight:bold;color:{color}'>{text}</div>"
            f"{detail}{sent}")


def state_html(state: dict) -> str:
    """Sim time, real-time factor, lateness p99, missed deadlines."""
    rows = [("sim time", _fmt(state.get("time"), unit=" s", digits=6)),
            ("real-time factor", _fmt(state.get("rtf"), digits=3)),
            ("lateness p99", _fmt(state.get("lateness_p99"), 1e3, " ms", 3)),
            ("missed deadlines", _fmt(state.get("missed"), digits=9))]
    return _table(rows)


def health_html(state: dict) -> str:
    """Per device: sample age, flags, and how long its telemetry has been silent."""
    devs = state.get("devices") or {}
    if not devs:
        return "<b>devices</b><br>none in this run"
    rows = [(name, f"sample age {_fmt(d['sample_age'], 1e3, ' ms', 3)}, flags "
                   f"{_fmt(d['device_flags'], digits=6)}, silent {d['silent']:.1f} s")
            for name, d in devs.items()]
    return "<b>devices</b>" + _table(rows)


def faults_html(faults: Sequence[dict]) -> str:
    """The fault/event log, newest first."""
    if not faults:
        return "<b>faults</b><br>none"
    lines = [f"<li>t = {f.get('t', float('nan')):.6g} s <b>{html.escape(str(f.get('source')))}"
             f"</b> {html.escape(str(f.get('kind')))} ({html.escape(str(f.get('action')))}): "
             f"{html.escape(str(f.get('message')))}</li>" for f in reversed(faults)]
    return f"<b>faults</b><ul style='margin:0;padding-left:18px'>{''.join(lines)}</ul>"


def _table(rows) -> str:
    cells = "".join(f"<tr><td style='padding-right:12px'>{html.escape(k)}</td>"
                    f"<td><b>{html.escape(v)}</b></td></tr>" for k, v in rows)
    return f"<table style='font-size:15px'>{cells}</table>"


def _page(title: str, status, controls: list, figs: list, side: list):
    from bokeh.layouts import column, row
    from bokeh.models import Div
    head = Div(text=f"<h2 style='margin:4px 0'>{html.escape(title)}</h2>")
    top = row([status, *controls], sizing_mode="stretch_width")
    body = row([column(figs, sizing_mode="stretch_width"),
                column(side, width=380)], sizing_mode="stretch_width")
    return column([head, top, body], sizing_mode="stretch_width")


def live_document(feed, panels: Sequence[Panel] | Callable[[], Sequence[Panel]], estop: Callable[[str], None] | None,
                  authorised: Callable = lambda doc: True, title: str = "",
                  window_s: float = 30.0, period_ms: int = 250,
                  min_push_s: float = 0.04, probe: str | None = None):
    """A Bokeh application function: the live page of ``feed``.

    ``estop(by)`` sends the run's e-stop (None: no button); ``authorised(doc)`` says if
    the session may use it. ``panels`` may be a function (called per page, e.g. one
    panel per component seen so far). New rows are streamed to the plots as the feed
    completes them (its listeners schedule the session's next tick; at most one push per
    ``min_push_s``, each redraws the plots) and at least every ``period_ms``, with the state, health and fault texts; the plots scroll over the
    last ``window_s``. ``probe``: a column holding wall-clock
    stamps (s since the epoch); the page then records, in ``window.cosim_latency``,
    Date.now() minus the stamp of every new row at the next animation frame (ms; the
    probe assumes the rows do not roll over).
    """
    from bokeh.models import Button, ColumnDataSource, CustomJS, DataRange1d, Div

    def make(doc):
        ok = authorised(doc)
        pans = list(panels() if callable(panels) else panels)
        cols = source_columns(pans)
        if probe and probe not in cols:
            cols.append(probe)
        empty = add_errors({c: [] for c in ("time", "wall", *cols)}, pans)
        source = ColumnDataSource(empty, name="telemetry")
        figs = figures(source, pans, DataRange1d(follow="end", follow_interval=window_s,
                                                   range_padding=0.0))
        js = "window.cosim_updates = (window.cosim_updates || 0) + 1;"
        if probe:
            js += ("const d = source.data[col]; const seen = window.cosim_seen || 0;"
                   "const stamps = Array.from(d.slice(Math.min(seen, d.length)));"
                   "window.cosim_seen = d.length;"
                   "requestAnimationFrame(() => { const now = Date.now();"
                   " const out = (window.cosim_latency ||= []);"
                   " for (const v of stamps) { if (v > 0) out.push(now - 1000 * v); } });")
        source.js_on_change("streaming", CustomJS(args=dict(source=source, col=probe or ""),
                                                  code=js))
        status = Div(text=status_html(feed.state()), name="status", width=560)
        state = Div(text=state_html({}), name="state", width=320)
        health = Div(text=health_html({}), name="health", width=360)
        log = Div(text=faults_html([]), name="faults", width=360)
        sent: list[str] = []
        controls = [state]
        if estop is not None and ok:
            button = Button(label="E-STOP", button_type="danger", name="estop", width=260,
                            height=90, stylesheets=[
                                ":host .bk-btn { font-size: 34px; font-weight: bold; }"])

            def press():
                if not authorised(doc):      # checked on the server, per session
                    return
                estop("the cosim ui page")
                sent.append(time.strftime("%H:%M:%S"))
                button.label = "E-STOP SENT"
                status.text = status_html(feed.state(), sent[-1])
            button.on_click(press)
            controls.insert(0, button)
        cursor, queued, last = [0], [False], [0.0]
        shown = {}

        def stream():
            wait = last[0] + min_push_s - time.monotonic()
            if wait > 0:                # at most 1 / min_push_s pushes a second: the
                doc.add_timeout_callback(stream, 1e3 * wait)    # browser redraws each
                return
            queued[0] = False
            last[0] = time.monotonic()
            n, data = feed.since(cursor[0], cols)
            if data["time"]:
                source.stream(add_errors(data, pans), rollover=feed.capacity)
            cursor[0] = n

        def wake():                     # a Zenoh thread: new rows; the only thread-safe call
            if not queued[0]:
                queued[0] = True
                doc.add_next_tick_callback(stream)

        def update():
            stream()
            st = feed.state()
            for div, text in ((status, status_html(st, sent[-1] if sent else None)),
                              (state, state_html(st)), (health, health_html(st)),
                              (log, faults_html(st["faults"]))):
                if shown.get(div.name) != text:
                    div.text = shown[div.name] = text
        if ok:
            update()
            doc.add_periodic_callback(update, period_ms)
            feed.listeners.append(wake)
            doc.on_session_destroyed(lambda ctx: feed.listeners.remove(wake))
            page = _page(title or f"cosim run {feed.run}", status, controls, figs, [health, log])
        else:
            page = Div(text="<h2>access refused</h2>", name="status")
        doc.add_root(page)
        doc.title = f"cosim ui: {feed.run}"
    return make


def replay_document(frame, panels: Sequence[Panel], faults: Sequence[dict], summary: dict,
                    title: str = "", max_points: int = 20000):
    """A Bokeh application function: a finished run's recording (a DataFrame with
    ``time``) with a time slider; the cursor on every panel and the values at it follow."""
    from bokeh.models import ColumnDataSource, Div, Slider, Span
    cols = [c for c in source_columns(panels) if c in frame.columns]
    missing = [c for c in source_columns(panels) if c not in frame.columns]
    if missing:
        raise UserError(f"not in the recording: {', '.join(missing)}", "--signal")
    if len(frame) < 1:
        raise UserError("the recording is empty", "--replay")
    stride = max(1, math.ceil(len(frame) / max_points))
    shown = frame.iloc[::stride]
    data = add_errors({c: shown[c].tolist() for c in ("time", *cols)}, panels)
    times = frame["time"].to_numpy()
    t0, t1 = float(times[0]), float(times[-1])
    step = float(times[1] - times[0]) if len(times) > 1 else 1.0

    def values_at(t: float) -> list[tuple[str, str]]:
        i = int(min(len(times) - 1, max(0, times.searchsorted(t))))
        return [("time", _fmt(float(times[i]), unit=" s", digits=6))] + [
            (c, _fmt(float(frame[c].iloc[i]), digits=6)) for c in cols]

    def make(doc):
        source = ColumnDataSource(data, name="recording")
        figs = figures(source, panels)
        spans = []
        for i, f in enumerate(figs):
            s = Span(location=t0, dimension="height", line_color="black", line_dash="dashed",
                     name=f"cursor{i}")
            f.add_layout(s)
            spans.append(s)
        slider = Slider(start=t0, end=t1 if t1 > t0 else t0 + step, value=t0, step=step,
                        title="time (s)", name="slider", sizing_mode="stretch_width")
        readout = Div(text=_table(values_at(t0)), name="readout", width=360)

        def moved(attr, old, new):
            for s in spans:
                s.location = new
            readout.text = _table(values_at(new))
        slider.on_change("value", moved)
        st = {"end": {"status": summary.get("status", "?"),
                      "exit_code": summary.get("exit_code"), "error": summary.get("error")},
              "faults": list(faults)}
        rt = summary.get("realtime") or {}
        state = {"time": summary.get("t_end"), "rtf": summary.get("real_time_factor"),
                 "lateness_p99": (rt.get("lateness_s") or {}).get("p99"),
                 "missed": rt.get("missed_deadlines")}
        status = Div(text="<div style='font-size:14px'>replay</div>" + status_html(st),
                     name="status", width=560)
        page = _page(title or "replay", status, [Div(text=state_html(state), name="state")],
                     [slider, *figs], [readout, Div(text=faults_html(faults), name="faults")])
        doc.add_root(page)
        doc.title = f"cosim ui replay: {title}"
    return make
