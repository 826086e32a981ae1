"""cosim and libcosim side by side on every system file under a folder.

Finds ``*.ssp``, ``*.ssd`` and ``*.xml`` files whose root is ``OspSystemStructure``
under DATA_DIR (libcosim's ``tests/data``, for instance), runs each in cosim
(``cosim run FILE --stop T [--step H]``) and in libcosimpy (``from_ssp_file`` /
``from_osp_config_file``, stepped to the same stop), each in a process of its
own (an FMU's globals are never shared by the two), and compares the real
outputs both record at the times both reach: per system the largest absolute
and relative difference (relative to max(|libcosim|, 1e-9)) and the variable
where it is. The stop is the file's own, else its start + ``--duration``; the
step the file's own, else ``--step`` (given to both). A tool that refuses a file is reported
with its message.

    python tools/peer/libcosim_systems.py DATA_DIR [--json] [--duration 1.0] [--step 1e-3]
        [--libcosim-conventions]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from cosim.timebase import to_ns

TIMEOUT = 600       # s, per tool and file
TINY = 1e-9


def system_files(root: Path) -> list[Path]:
    """The SSP and OSP-IS system files under ``root``, sorted."""
    from cosim.ssp import parse_xml
    found = []
    for p in sorted(root.rglob("*")):
        if p.suffix.lower() in (".ssp", ".ssd"):
            found.append(p)
        elif p.suffix.lower() == ".xml":
            try:
                if parse_xml(p).tag == "ospis:OspSystemStructure":
                    found.append(p)
            except Exception:  # noqa: BLE001 - not a system file
                pass
    return found


def own_times(path: Path) -> tuple[float, float | None, float | None, list[float]]:
    """(start, stop, step, the components' own steps) the file gives itself, None
    where it gives none (0, None, None, [] when cosim cannot read it)."""
    from cosim.scenario.loader import system_data
    try:
        data, _ = system_data(path)
    except Exception:  # noqa: BLE001 - cosim refuses it: the run says why
        return 0.0, None, None, []
    steps = [c["step"] for c in data["components"].values() if c.get("step")]
    return data.get("start", 0.0), data.get("stop"), data.get("base_step"), steps


# --- the two runs, each in its own process ------------------------------------
def run_cosim(path: Path, stop: float, step: float | None, out: Path) -> dict:
    """cosim's recording of ``path``: {"time_ns": [...], "values": {name: [...]}}."""
    from cosim.errors import UserError
    from cosim.observers import read_recording
    from cosim.scenario import run_scenario
    try:
        s = run_scenario(path, out / "cosim", plot=False, stop=stop, step=step)
    except UserError as e:
        return {"refused": str(e)}
    if s["status"] != "completed":
        return {"refused": f"run {s['status']}: {s.get('error')}"}
    rec = read_recording(out / "cosim")
    values = {c: rec[c].to_numpy(float).tolist() for c in rec.columns
              if c != "time" and rec[c].dtype.kind in "fi"}
    return {"time_ns": np.round(rec["time"].to_numpy() * 1e9).astype(np.int64).tolist(),
            "values": values, "warnings": s.get("warnings", [])}


def run_libcosim(path: Path, stop: float, step: float | None) -> dict:
    """libcosim's real outputs of ``path`` after every step up to ``stop``."""
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    try:
        if path.suffix.lower() == ".xml":
            ex = CosimExecution.from_osp_config_file(str(path))
        elif step is None:
            ex = CosimExecution.from_ssp_file(str(path))
        else:
            ex = CosimExecution.from_ssp_file(str(path), step_size=round(step * 1e9))
    except AssertionError as e:
        return {"refused": str(e)}
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    watch = []
    for s in ex.slave_infos():
        for v in ex.slave_variables(s.index):
            if (v.type == CosimVariableType.REAL.value
                    and v.causality == CosimVariableCausality.OUTPUT.value):
                watch.append((s.index, v.reference, f"{s.name.decode()}.{v.name.decode()}"))
    stop_ns = round(stop * 1e9)
    times, rows = [], []
    while ex.status().current_time < stop_ns:
        if not ex.step(1):
            return {"refused": "a step failed", "time_ns": times}
        times.append(ex.status().current_time)
        rows.append([obs.last_real_values(i, [vr])[0] for i, vr, _ in watch])
    cols = np.array(rows, dtype=float).reshape(len(rows), len(watch))
    return {"time_ns": times, "values": {n: cols[:, k].tolist()
                                         for k, (_, _, n) in enumerate(watch)}}


def libcosim_conventions() -> None:
    """Diagnostic (``--libcosim-conventions``): cosim's FMU steps as libcosim makes
    them, so what is left of a difference is not these two: the step size passed is
    ``t(n+1) - t(n)`` in double (libcosim's ``to_double_duration``; cosim passes the
    step itself, which differs from it in the last bits), and
    ``noSetFMUStatePriorToCurrentPoint`` is always true (cosim promises it only for
    FMUs that cannot roll back)."""
    from cosim.fmi import importer
    make = importer.FmuComponent._make_do_step

    def patched(self):
        if not self.fmi3:
            self._step_args[3].value = 1
        do_step = make(self)

        def step(t, dt):
            t_ns, dt_ns = round(t * 1e9), round(dt * 1e9)
            return do_step(t, (t_ns + dt_ns) / 1e9 - t_ns / 1e9)
        return step
    importer.FmuComponent._make_do_step = patched


def _worker(argv: list[str]) -> None:
    tool, path, stop, step, out, conventions = argv
    if conventions == "libcosim" and tool == "cosim":
        libcosim_conventions()
    step_v = None if step == "none" else float(step)
    result = (run_cosim(Path(path), float(stop), step_v, Path(out)) if tool == "cosim"
              else run_libcosim(Path(path), float(stop), step_v))
    (Path(out) / f"{tool}.json").write_text(json.dumps(result))


def _in_process(tool: str, path: Path, stop: float, step: float | None, out: Path,
                conventions: str) -> dict:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(Path(__file__).resolve().parents[2]), os.environ.get("PYTHONPATH", "")])}
    try:
        p = subprocess.run([sys.executable, __file__, "--worker", tool, str(path), str(stop),
                            "none" if step is None else repr(step), str(out), conventions],
                           capture_output=True, text=True, timeout=TIMEOUT, env=env)
    except subprocess.TimeoutExpired:
        return {"refused": f"no result in {TIMEOUT} s"}
    f = out / f"{tool}.json"
    if not f.exists():
        tail = (p.stderr.strip().splitlines() or ["(no output)"])[-1]
        return {"refused": f"process exited {p.returncode}: {tail}"}
    return json.loads(f.read_text())


def compare(a: dict, b: dict, every_ns: int = 1) -> dict:
    """Largest differences of the variables both record, at the times both reach that
    are multiples of ``every_ns`` (cosim ``a`` interpolated linearly to ``b``'s times
    when ``b`` stepped off ``a``'s grid, as libcosim's adaptive ECCO does).

    ``every_ns``: the least common multiple of the components' steps. Between those
    times the two record a slower component differently: libcosim shows its outputs
    from the end of its step, cosim's recorder from the first base step after it
    started (the others see them from the end in both)."""
    common = sorted(set(a["values"]) & set(b["values"]))
    ta, tb = np.array(a["time_ns"]), np.array(b["time_ns"])
    both, ia, ib = np.intersect1d(ta, tb, return_indices=True)
    interpolated = len(both) < len(tb) and len(ta) > 1
    if interpolated:
        ib = np.flatnonzero((tb >= ta[0]) & (tb <= ta[-1]))
        both = tb[ib]
    keep = both % every_ns == 0
    both, ib = both[keep], ib[keep]
    if not interpolated:
        ia = ia[keep]
    out = {"variables": len(common), "times": int(len(both)), "interpolated": interpolated,
           "max_abs": 0.0, "max_rel": 0.0, "worst": None}
    for name in common:
        x = np.array(a["values"][name])
        x = np.interp(both, ta, x) if interpolated else x[ia]
        y = np.array(b["values"][name])[ib]
        both_nan = np.isnan(x) & np.isnan(y)        # both tools blew up alike: agree
        out["nan_both"] = out.get("nan_both", 0) + int(both_nan.sum())
        d = np.where(both_nan, 0.0, np.abs(x - y))
        if not len(d):
            continue
        rel = d / np.maximum(np.abs(y), TINY)
        if np.isnan(d).any():                       # NaN in one tool only
            out.update(max_abs=float("nan"), max_rel=float("nan"), worst=name)
            break
        if d.max() > out["max_abs"]:
            out["max_abs"], out["worst"] = float(d.max()), name
        out["max_rel"] = max(out["max_rel"], float(rel.max()))
    return out


def run_all(root: Path, duration: float, step: float, conventions: str = "cosim") -> dict:
    systems = []
    for path in system_files(root):
        start, own_stop, own_step, steps = own_times(path)
        s_stop = own_stop if own_stop is not None else start + duration
        s_step = None if own_step is not None else step
        entry: dict = {"file": str(path.relative_to(root)), "stop": s_stop,
                       "step": own_step if own_step is not None else step,
                       "step_from": "file" if own_step is not None else "--step",
                       "stop_from": "file" if own_stop is not None else "start + --duration"}
        with tempfile.TemporaryDirectory(prefix="cosim_peer_") as tmp:
            results = {}
            for tool in ("cosim", "libcosim"):
                d = Path(tmp) / tool
                d.mkdir()
                results[tool] = _in_process(tool, path, s_stop, s_step, d, conventions)
        for tool, r in results.items():
            entry[tool] = "refused: " + r["refused"] if "refused" in r else "ran"
        if all("refused" not in r for r in results.values()):
            every = math.lcm(*(to_ns(h) for h in steps)) if steps else 1
            entry["compared_every_s"] = every / 1e9 if steps else None
            entry.update(compare(results["cosim"], results["libcosim"], every))
        systems.append(entry)
    return {"data_dir": str(root), "fmu_step_conventions": conventions, "systems": systems}


def _table(report: dict) -> str:
    lines = [f"{'file':58} {'cosim':8} {'libcosim':8} {'vars':>4} {'times':>6} "
             f"{'max abs':>9} {'max rel':>9}  worst"]
    for s in report["systems"]:
        ran = [("ran" if s[t] == "ran" else "refused") for t in ("cosim", "libcosim")]
        if "max_abs" in s:
            lines.append(f"{s['file']:58} {ran[0]:8} {ran[1]:8} {s['variables']:4d} "
                         f"{s['times']:6d} {s['max_abs']:9.2e} {s['max_rel']:9.2e}  {s['worst']}")
        else:
            lines.append(f"{s['file']:58} {ran[0]:8} {ran[1]:8}")
        for t in ("cosim", "libcosim"):
            if s[t] != "ran":
                lines.append(f"    {t}: {s[t]}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--worker"]:
        _worker(argv[1:])
        return 0
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("data_dir", type=Path)
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--duration", type=float, default=1.0,
                   help="run files without a stop time this long (s, default 1)")
    p.add_argument("--step", type=float, default=1e-3,
                   help="base step (s) for files without one (default 0.001)")
    p.add_argument("--libcosim-conventions", action="store_true",
                   help="diagnostic: cosim calls fmi2DoStep as libcosim does (see "
                        "libcosim_conventions)")
    args = p.parse_args(argv)
    report = run_all(args.data_dir.resolve(), args.duration, args.step,
                     "libcosim" if args.libcosim_conventions else "cosim")
    print(json.dumps(report, indent=2) if args.json else _table(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
