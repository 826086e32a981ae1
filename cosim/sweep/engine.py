"""Run a campaign's cases as Dask tasks, one case per task, on worker processes.

The embedded default is a ``LocalCluster`` of worker processes listening on
127.0.0.1 (no dashboard); ``scheduler="tcp://HOST:PORT"`` uses an existing Dask
scheduler instead (its workers must see the output directory at the same path).
Each task runs :func:`cosim.scenario.runner.run_scenario` on the case's resolved
scenario in ``DIR/cases/<key>/`` and writes ``result.json`` there before it
returns, so a case that finished is never lost, whatever happens to the driver
or the other workers. A case that raises, fails or overruns its timeout is
recorded with its error and the campaign goes on.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import shutil
import time
import traceback
from pathlib import Path
from typing import Callable

from ..errors import UserError
from . import catalog
from .cases import Campaign, Case, check

log = logging.getLogger(__name__)

#: extra wall time (s) after a case's timeout before the driver gives up on its task
GRACE = 30.0


class CaseTimeout(Exception):
    """A case ran longer than its wall-time budget."""


def _deadline(timeout: float) -> Callable[[float], None]:
    end = time.monotonic() + timeout

    def progress(_fraction: float) -> None:
        if time.monotonic() > end:
            raise CaseTimeout(f"timed out after {timeout:g} s of wall time")
    return progress


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=str))
    os.replace(tmp, path)


def run_case(key: str, text: str, out_dir: str, timeout: float, keep_recording: bool = True) -> dict:
    """Run one case (a Dask task): the scenario YAML ``text`` in ``out_dir``.

    Returns (and writes to ``out_dir/result.json``) the outcome: ``status``
    (``completed``, ``failed``: the run stopped on a component failure or safety
    stop, ``timeout``, ``error``: bad input or an exception), ``error``, the
    metric values by name, ``passed`` and the wall time in s."""
    from ..scenario.runner import run_scenario
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "scenario.yaml"
    path.write_text(text)
    t0 = time.perf_counter()
    res = {"case": key, "status": "error", "error": None, "metrics": {}, "passed": None,
           "run_id": None, "recording": None, "output": str(out), "host": os.uname().nodename,
           "pid": os.getpid()}
    try:
        s = run_scenario(path, out, progress=_deadline(timeout), plot=False)
        res.update(status="completed" if s["status"] == "completed" else "failed",
                   error=s.get("error"), run_id=s.get("run_id"), passed=s.get("passed"),
                   recording=s.get("recording"), steps=s.get("steps"),
                   metrics={o["name"]: o["value"] for o in s.get("expectations", [])},
                   checks={o["name"]: o["passed"] for o in s.get("expectations", [])})
    except CaseTimeout as e:
        res.update(status="timeout", error=str(e), passed=False)
    except UserError as e:
        res.update(error=str(e), passed=False)
    except Exception as e:  # noqa: BLE001 - a case that raises is a recorded result
        res.update(error=f"{type(e).__name__}: {e}", passed=False,
                   traceback=traceback.format_exc(limit=8))
    res["wall_time"] = time.perf_counter() - t0
    if res["recording"] is None:      # stopped by an exception: what was flushed to disk
        found = sorted(out.glob("recording*"))
        res["recording"] = str(found[0]) if found else None
    if not keep_recording and res.get("recording"):
        rec = Path(res["recording"])
        shutil.rmtree(rec, ignore_errors=True) if rec.is_dir() else rec.unlink(missing_ok=True)
        res["recording"] = None
    _write_json(out / "result.json", res)
    return res


def _lost(case: Case, out: Path, status: str, error: str) -> dict:
    """The result the driver records for a task that never returned."""
    res = {"case": case.key, "status": status, "error": error, "metrics": {}, "passed": False,
           "run_id": None, "recording": None, "output": str(out), "wall_time": math.nan}
    out.mkdir(parents=True, exist_ok=True)
    _write_json(out / "result.json", res)
    return res


def client_for(workers: int | None = None, scheduler: str | None = None, n_cases: int = 1,
               connect_timeout: float = 10.0):
    """A Dask client: on ``scheduler`` or on a new loopback ``LocalCluster``
    (``workers`` processes, default: the CPU count, at most ``n_cases``)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise UserError("cosim sweep needs Dask: pip install 'cosim[sweep]' "
                        "(dask and distributed)") from None
    if scheduler:
        try:
            return Client(scheduler, timeout=connect_timeout), None
        except (OSError, TimeoutError) as e:
            raise UserError(f"cannot reach the Dask scheduler {scheduler}: {e}") from None
    n = workers or max(1, min(os.cpu_count() or 1, n_cases))
    quiet = logging.getLogger().getEffectiveLevel() > logging.INFO
    if quiet:        # Dask logs every worker start and stop at INFO
        logging.getLogger("distributed").setLevel(logging.ERROR)
    # loopback only; the scheduler's HTTP server on a free loopback port, no dashboard
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address="127.0.0.1:0",
                           scheduler_kwargs={"dashboard": False},
                           silence_logs=logging.ERROR if quiet else logging.INFO)
    return Client(cluster), cluster


@contextlib.contextmanager
def dask_pool(fn, *head, workers: int | None = None, scheduler: str | None = None):
    """``pool(items) -> [fn(*head, item, ...)]``, each call a Dask task, on a client as
    :func:`client_for` makes it (closed on exit). An item that is a tuple is spread."""
    client, cluster = client_for(workers, scheduler, n_cases=os.cpu_count() or 1)

    def pool(items: list) -> list:
        args = [it if isinstance(it, tuple) else (it,) for it in items]
        futures = [client.submit(fn, *head, *a, pure=False) for a in args]
        return client.gather(futures)
    try:
        yield pool
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(campaign: Campaign, out_dir, workers: int | None = None,
              scheduler: str | None = None, retry_failed: bool = False,
              on_result: Callable[[int, int, dict], None] | None = None,
              client=None) -> dict:
    """Run the cases of ``campaign`` not yet done in ``out_dir``; returns a summary.

    ``on_result(done, total, result)`` is called after each case. ``client``:
    an existing Dask client (then ``workers`` and ``scheduler`` are ignored)."""
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    sweep = campaign.sweep
    catalog.write_plan(out, campaign)
    done = catalog.read_results(out)
    todo = [c for c in campaign.cases if c.key not in done or
            (retry_failed and done[c.key]["status"] != "completed")]
    skipped = len(campaign.cases) - len(todo)
    t0 = time.perf_counter()
    own = client is None
    cluster = None
    finished = 0
    if todo:
        check(campaign)
        if own:
            client, cluster = client_for(workers, scheduler, len(todo))
        try:
            finished = _drive(client, campaign, todo, out, on_result, skipped)
        finally:
            if own:
                client.close()
                if cluster is not None:
                    cluster.close()
            # interrupted too: the catalog lists every case finished so far
            catalog.write_catalog(out, campaign, catalog.read_results(out))
    results = catalog.read_results(out)
    df = catalog.write_catalog(out, campaign, results)
    counts = df["status"].value_counts().to_dict() if len(df) else {}
    return {"sweep": campaign.name, "output": str(out), "catalog": str(out / catalog.CATALOG),
            "cases": len(campaign.cases), "run": finished, "skipped": skipped,
            "status": {k: int(v) for k, v in counts.items()},
            "passed": int((df["passed"] == True).sum()) if len(df) else 0,  # noqa: E712
            "wall_time": time.perf_counter() - t0, "timeout": sweep.timeout}


def _slots(client) -> int:
    info = client.scheduler_info()
    n = sum(w.get("nthreads", 1) for w in info.get("workers", {}).values())
    return max(1, n)


def _drive(client, campaign: Campaign, todo: list[Case], out: Path, on_result, skipped) -> int:
    """Keep every worker thread busy with one case; collect, record and time out."""
    from distributed import wait
    sweep = campaign.sweep
    pending = list(todo)
    running: dict = {}           # future -> (case, submitted at)
    total, n = len(campaign.cases), skipped
    last_write = 0.0
    while pending or running:
        slots = _slots(client)
        while pending and len(running) < slots:
            case = pending.pop(0)
            fut = client.submit(run_case, case.key, case.text, str(out / "cases" / case.key),
                                sweep.timeout, sweep.record, pure=False,
                                key=f"cosim-case-{case.key}-{time.time_ns()}")
            running[fut] = (case, time.monotonic())
        try:
            wait(list(running), timeout=1.0, return_when="FIRST_COMPLETED")
        except TimeoutError:
            pass
        now = time.monotonic()
        for fut in list(running):
            case, since = running[fut]
            case_out = out / "cases" / case.key
            if fut.done():
                try:
                    r = fut.result()
                except Exception as e:  # noqa: BLE001 - a lost worker, a pickling error...
                    r = _lost(case, case_out, "error", f"{type(e).__name__}: {e}")
            elif now - since > sweep.timeout + GRACE:
                r = _lost(case, case_out, "timeout",
                          f"no answer {sweep.timeout + GRACE:g} s after the case started "
                          "(its worker process was ended)")
                _stop_holder(client, fut)
            else:
                continue
            del running[fut]
            n += 1
            if on_result:
                on_result(n, total, r)
            if time.monotonic() - last_write > 2.0:    # a catalog that follows the campaign
                catalog.write_catalog(out, campaign, catalog.read_results(out))
                last_write = time.monotonic()
    return n - skipped


def _stop_holder(client, fut) -> None:
    """Cancel a hung task and end the worker process running it (its thread cannot be
    stopped); a worker under a nanny (the default) is started again by it."""
    try:
        holders = [w for w, keys in client.processing().items() if fut.key in keys]
        fut.cancel()
        if holders:
            client.run(os._exit, 1, workers=holders, on_error="ignore")
    except Exception as e:  # noqa: BLE001 - the campaign goes on regardless
        log.warning("could not stop the worker of a hung case: %s", e)
