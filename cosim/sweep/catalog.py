"""The results catalog of a campaign directory.

Layout of ``DIR``: ``sweep.json`` (the plan: parameters and every case's key and
values), ``cases/<key>/`` (one case: ``scenario.yaml``, its recording,
``summary.json``, ``result.json``) and ``catalog.parquet``: one row per case of
the plan with its index, key, parameter values (one column per parameter, named
as in the sweep file), metric values (one column per metric name), ``status``,
``passed``, ``error``, ``wall_time`` (s), ``run_id``, ``output`` and
``recording``. The schema metadata ``cosim.sweep`` lists which columns are
parameters and which metrics.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ..errors import UserError

CATALOG = "catalog.parquet"
PLAN = "sweep.json"
FIXED = ["index", "case", "status", "passed", "error", "wall_time", "run_id", "output",
         "recording"]


def write_plan(out: Path, campaign) -> None:
    plan = {"sweep": campaign.name, "file": str(campaign.src.path), "scenario":
            str(campaign.base_path), "design": campaign.sweep.design,
            "parameters": campaign.parameters,
            "cases": [{"index": c.index, "case": c.key, "params": c.params}
                      for c in campaign.cases]}
    (out / PLAN).write_text(json.dumps(plan, indent=2, default=str))


def read_results(out: Path) -> dict[str, dict]:
    """Every case result found under ``out/cases``, by case key."""
    results = {}
    for f in sorted((Path(out) / "cases").glob("*/result.json")):
        try:
            r = json.loads(f.read_text())
        except (OSError, ValueError):
            continue          # a result being written: the case counts as not done
        results[r.get("case", f.parent.name)] = r
    return results


def build_table(plan: dict, results: dict[str, dict]) -> tuple[pd.DataFrame, dict]:
    """The catalog rows of the plan's cases that have a result."""
    rows, metric_names = [], []
    for c in plan["cases"]:
        r = results.get(c["case"])
        if r is None:
            continue
        for m in r.get("metrics", {}):
            if m not in metric_names:
                metric_names.append(m)
        rows.append((c, r))
    records = []
    for c, r in rows:
        rec = {"index": c["index"], "case": c["case"]}
        for p in plan["parameters"]:
            rec[p] = c["params"].get(p)
        for m in metric_names:
            v = r.get("metrics", {}).get(m)
            rec[m] = math.nan if v is None else float(v)
        for k in FIXED[2:]:
            rec[k] = r.get(k)
        records.append(rec)
    cols = ["index", "case"] + plan["parameters"] + metric_names + FIXED[2:]
    df = pd.DataFrame.from_records(records, columns=cols)
    for p in plan["parameters"]:      # one Parquet type per column: mixed values as text
        kinds = {type(v) for v in df[p] if v is not None}
        if len(kinds) > 1 and not kinds <= {int, float}:
            df[p] = df[p].map(lambda v: None if v is None else str(v))
    df["passed"] = df["passed"].astype("boolean")
    df["wall_time"] = df["wall_time"].astype(float)
    meta = {"sweep": plan["sweep"], "parameters": plan["parameters"], "metrics": metric_names}
    return df, meta


def write_catalog(out: Path, campaign, results: dict[str, dict]) -> pd.DataFrame:
    plan = json.loads((Path(out) / PLAN).read_text())
    df, meta = build_table(plan, results)
    table = pa.Table.from_pandas(df, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                           b"cosim.sweep": json.dumps(meta).encode()})
    tmp = Path(out) / (CATALOG + ".tmp")
    pq.write_table(table, tmp)
    tmp.replace(Path(out) / CATALOG)
    return df


def read_catalog(out) -> tuple[pd.DataFrame, dict]:
    """The catalog of campaign directory ``out`` and its metadata."""
    path = Path(out) / CATALOG
    if not path.exists():
        raise UserError(f"{out} has no {CATALOG} (not a sweep output directory?)")
    table = pq.read_table(path)
    meta = json.loads(table.schema.metadata[b"cosim.sweep"])
    return table.to_pandas(), meta
