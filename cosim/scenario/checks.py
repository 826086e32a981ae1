"""Every reference a scenario makes, checked against its built system (validate and run).

One function, :func:`check_references`, serves ``cosim validate`` and ``cosim run``,
so a file that validates does not then fail its run on a name: recorded
variables (known components, ``component.*`` the only wildcard, no String
variable named), expectation signals and references, plot signals and file
type, and times that must lie in [start, stop] (expect windows, the plot
window, event times). Each error names the file, line and key.
"""

from __future__ import annotations

from ..component import VarType
from ..errors import UserError
from ..observers import expand

_EPS = 1e-12    # s, the tolerance of a window's ends (metrics uses the same)


def _signals(sc):
    """(signal name, key path in the scenario) of every signal expect and plot read."""
    for i, e in enumerate(sc.expect):
        yield e.signal, ("expect", i, "signal")
        if isinstance(e.reference, str):
            yield e.reference, ("expect", i, "reference")
    if sc.plot:
        for i, p in enumerate(sc.plot.panels):
            for j, name in enumerate(p.signals):
                yield name, ("plot", "panels", i, "signals", j)
            for j, name in enumerate(p.error or ()):
                yield name, ("plot", "panels", i, "error", j)


def _times(sc):
    """(start, end or None, key path, what) of every time the scenario gives."""
    for i, e in enumerate(sc.expect):
        if e.window:
            yield (*e.window, ("expect", i, "window"), "expect window")
    for i, ev in enumerate(sc.events):
        if ev.at is not None:
            yield ev.at, None, ("events", i, "at"), "event time"
    if sc.plot and sc.plot.window:
        yield (*sc.plot.window, ("plot", "window"), "plot window")


def _figure_types() -> set[str]:
    from matplotlib.backend_bases import FigureCanvasBase
    return set(FigureCanvasBase.get_supported_filetypes())


def check_references(sc, src, system) -> tuple[list[str], list[str]]:
    """(variables to record, warnings) for scenario ``sc`` built into ``system``.

    Raises :class:`UserError` located at the first bad reference.
    """
    record = sc.record.variables
    try:
        refs, skipped = expand(system, record)
    except UserError as e:      # locate: which entry of record.variables
        for i, r in enumerate(record or ()):
            try:
                expand(system, [r])
            except UserError:
                raise UserError(e.message, src.where("record", "variables", i)) from None
        raise
    for name, keys in _signals(sc):
        try:
            _, var = system.variable(name)
        except UserError as e:
            raise UserError(e.message, src.where(*keys)) from None
        if var.type == VarType.STRING:
            raise UserError(f"{name} is a String variable; expect and plot need numbers",
                            src.where(*keys))
        refs.append(name)
    warnings = []
    for t0, t1, keys, what in _times(sc):
        if what == "event time" and t0 > sc.stop + _EPS:   # e.g. a shortened run or sweep case
            warnings.append(f"{src.where(*keys)}: event time {t0} s is after stop "
                            f"({sc.stop} s): it never fires")
            continue
        inside = sc.start - _EPS <= t0 <= sc.stop + _EPS and (
            t1 is None or sc.start - _EPS <= t1 <= sc.stop + _EPS)
        if not inside:
            span = f"{t0} s" if t1 is None else f"[{t0}, {t1}] s"
            raise UserError(f"{what} {span} is outside the run [start, stop] = "
                            f"[{sc.start}, {sc.stop}] s", src.where(*keys))
    if sc.plot:
        suffix = sc.plot.file.rsplit(".", 1)[-1].lower() if "." in sc.plot.file else ""
        types = _figure_types()
        if suffix not in types:
            raise UserError(f"figure file '{sc.plot.file}': give one of the extensions "
                            f"{', '.join(sorted(types))}", src.where("plot", "file"))
    if skipped:
        warnings.append(f"not recorded (String outputs): {', '.join(skipped)}")
    return list(dict.fromkeys(refs)), warnings
