"""Expand a sweep file into its cases: each one a complete, resolved scenario.

A case is keyed by a hash of its resolved scenario (the base scenario with the
sweep's ``set:`` and the case's values applied, relative paths made absolute and
the sweep's extra metrics appended to ``expect:``), so a campaign that is run
again recognises the cases it has already done.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import sys
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from pydantic import ValidationError

from ..errors import UserError
from ..scenario import loader
from ..scenario.builder import resolve_paths
from ..scenario.schema import Scenario
from .schema import Sweep

_INDEX = re.compile(r"^(.*?)\[(\d+)\]$")


@dataclass
class Case:
    index: int
    params: dict                   # parameter key as written -> value
    scenario: dict                 # the resolved scenario (YAML data)
    key: str = field(default="")   # hash of the resolved scenario

    def __post_init__(self):
        canon = json.dumps(self.scenario, sort_keys=True, default=str, separators=(",", ":"))
        self.key = hashlib.sha256(canon.encode()).hexdigest()[:16]

    @property
    def text(self) -> str:
        return yaml.safe_dump(self.scenario, sort_keys=False)


@dataclass
class Campaign:
    sweep: Sweep
    src: loader.Source
    base_path: Path
    parameters: list[str]          # the varied keys, in order
    cases: list[Case]
    places: dict = field(default_factory=dict)   # key -> (its key path, its place in the file)

    @property
    def name(self) -> str:
        return self.sweep.name or self.src.path.stem


def key_path(key: str, base: dict, where: str) -> tuple:
    """``components.ctrl.parameters.kp`` / ``ctrl.kp`` / ``events[1].set`` as a key tuple."""
    parts: list = []
    for part in key.split("."):
        m = _INDEX.match(part)
        if m:
            parts += [m.group(1), int(m.group(2))] if m.group(1) else [int(m.group(2))]
        elif part:
            parts.append(part)
        else:
            raise UserError(f"'{key}' is not a key path like components.ctrl.parameters.kp", where)
    if parts and parts[0] not in Scenario.model_fields:
        if len(parts) == 2 and parts[0] in (base.get("components") or {}):
            parts = ["components", parts[0], "parameters", parts[1]]
        else:
            raise UserError(f"'{key}': no scenario key or component '{parts[0]}' (components: "
                            f"{', '.join(base.get('components') or {}) or 'none'})", where)
    node = base
    for i, p in enumerate(parts[:-1]):
        nxt = node[p] if _has(node, p) else None
        if nxt is None and p == "parameters" and isinstance(node, dict):
            nxt = node[p] = {}
        if not isinstance(nxt, (dict, list)):
            have = ".".join(f"[{x}]" if isinstance(x, int) else x
                            for x in parts[:i + 1]).replace(".[", "[")
            raise UserError(f"'{key}': the base scenario has no {have}", where)
        node = nxt
    if isinstance(node, list) and not _has(node, parts[-1]):
        raise UserError(f"'{key}': index {parts[-1]} is out of range", where)
    return tuple(parts)


def _has(node, p) -> bool:
    if isinstance(node, dict):
        return p in node
    return isinstance(node, list) and isinstance(p, int) and 0 <= p < len(node)


def _assign(data: dict, path: tuple, value) -> None:
    node = data
    for p in path[:-1]:
        if isinstance(node, dict) and node.get(p) is None:
            node[p] = {}
        node = node[p]
    node[path[-1]] = value


def _absolute_paths(data: dict, base_dir: Path) -> None:
    for spec in (data.get("components") or {}).values():
        if not isinstance(spec, dict):
            continue
        if isinstance(spec.get("fmu"), str) and not Path(spec["fmu"]).is_absolute():
            spec["fmu"] = str(base_dir / spec["fmu"])
        if isinstance(spec.get("parameters"), dict):
            spec["parameters"] = resolve_paths(spec["parameters"], base_dir)


def _plain(v):
    """numpy scalars as Python numbers (for YAML and hashing)."""
    return v.item() if isinstance(v, np.generic) else v


def _samples(spec, design: str) -> list[dict]:
    keys = list(spec.ranges)
    lo = np.array([spec.ranges[k][0] for k in keys], dtype=float)
    hi = np.array([spec.ranges[k][1] for k in keys], dtype=float)
    if design == "random":
        u = np.random.default_rng(spec.seed).random((spec.samples, len(keys)))
    else:
        from scipy.stats import qmc
        u = qmc.LatinHypercube(d=len(keys), seed=spec.seed).random(spec.samples)
    x = lo + u * (hi - lo)
    out = []
    for row in x:
        out.append({k: (int(round(v)) if k in spec.integer else float(v))
                    for k, v in zip(keys, row)})
    return out


def values(sweep: Sweep) -> list[dict]:
    """The varied values of each case, in order."""
    if sweep.grid is not None:
        keys = list(sweep.grid)
        return [dict(zip(keys, combo)) for combo in itertools.product(*sweep.grid.values())]
    if sweep.cases is not None:
        return [dict(c) for c in sweep.cases]
    design = sweep.design
    return _samples(getattr(sweep, design), design)


def expand(sweep: Sweep, src: loader.Source) -> Campaign:
    """Resolve every case of ``sweep`` (loaded from ``src``) against its base scenario."""
    base_path = Path(sweep.scenario)
    if not base_path.is_absolute():
        base_path = src.path.parent / base_path
    base_path = base_path.resolve()
    try:
        loader.load(base_path)            # the base scenario itself must be valid
    except UserError as e:
        if e.where:
            raise
        raise UserError(e.message, src.where("scenario")) from None
    base = yaml.safe_load(base_path.read_text())
    design = sweep.design
    rows = values(sweep)
    paths: dict[str, tuple] = {}
    places: dict[str, tuple] = {}
    for k in sweep.set:
        paths[k] = key_path(k, base, src.where("set", k))
        places[k] = (paths[k], src.where("set", k))
    for i, row in enumerate(rows):
        for k in row:
            if k not in paths:
                where = (src.where(design, i, k) if design == "cases" else
                         src.where(design, k) if design == "grid" else
                         src.where(design, "ranges", k))
                paths[k] = key_path(k, base, where)
                places[k] = (paths[k], where)
    parameters = list(dict.fromkeys(k for row in rows for k in row))
    extra = [m.model_dump(mode="json", exclude_none=True) for m in sweep.metrics]
    for m in extra:           # a metric without bounds is collected, never failed
        if "max" not in m and "min" not in m:
            m["max"] = sys.float_info.max      # scenarios take finite numbers only
    cases = []
    for i, row in enumerate(rows):
        data = copy.deepcopy(base)
        for k, v in list(sweep.set.items()) + list(row.items()):
            _assign(data, paths[k], _plain(v))
        _absolute_paths(data, base_path.parent)
        if extra:
            data["expect"] = list(data.get("expect") or []) + copy.deepcopy(extra)
        try:
            Scenario.model_validate(data)
        except ValidationError as e:
            err = e.errors()[0]
            loc = ".".join(str(x) for x in err["loc"])
            loc = f"scenario key {loc}: " if loc else ""
            where = src.where(design, i) if design == "cases" else src.where(design)
            raise UserError(f"case {i} {_fmt(row)}: {loc}"
                            f"{err['msg'].removeprefix('Value error, ')}", where) from None
        cases.append(Case(i, {k: _plain(v) for k, v in row.items()}, data))
    return Campaign(sweep, src, base_path, parameters, cases, places)


def _dotted(path: tuple) -> str:
    return ".".join(f"[{k}]" if isinstance(k, int) else str(k) for k in path).replace(".[", "[")


def check(campaign: Campaign) -> None:
    """Build (then free), in this process, the first case with each parameter key and
    look up its metrics' signals: a misspelt parameter or signal is a located error
    before any case runs. Skipped for scenarios with remote or device components."""
    from ..scenario.builder import build
    seen: set = set()
    for case in campaign.cases:
        if seen and set(case.params) <= seen:
            continue
        seen |= set(case.params)
        specs = (case.scenario.get("components") or {}).values()
        if any(isinstance(sp, dict) and (sp.get("remote") or sp.get("proxy")) for sp in specs):
            return
        sc, src = loader.parse(case.text, campaign.base_path.with_name(
            f"{campaign.base_path.name} (case {case.index})"))
        try:
            ex = build(sc, src)
            try:
                n_base = len(sc.expect) - len(campaign.sweep.metrics)
                for i, e in enumerate(sc.expect):
                    for key in ("signal", "reference"):
                        if isinstance(getattr(e, key), str):
                            try:
                                ex.system.variable(getattr(e, key))
                            except UserError as err:
                                raise UserError(err.message, campaign.src.where(
                                    "metrics", i - n_base, key) if i >= n_base else
                                    campaign.src.where("scenario")) from None
            finally:
                for entry in ex.system.entries.values():
                    entry.component.free()
        except UserError as e:
            tail = (e.where or "").rsplit(": ", 1)[-1]
            where = next((w for p, w in campaign.places.values() if _dotted(p) == tail),
                         e.where)
            raise UserError(f"case {case.index} {_fmt(case.params)}: {e.message}", where) from None


def _fmt(row: dict) -> str:
    return "(" + ", ".join(f"{k}={v}" for k, v in row.items()) + ")"


def load(path) -> Campaign:
    """Load, validate and expand the sweep file at ``path``."""
    sweep, src = loader.load(path, model=Sweep, what="sweep")
    return expand(sweep, src)
