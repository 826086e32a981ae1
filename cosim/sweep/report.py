"""``cosim sweep report DIR``: figures and a short summary of a campaign's catalog.

Figures: each metric against the first parameter, one curve per value of the
second (``metric_<name>.png``); with two or more parameters, a pass/fail map over
the first two (``passfail.png``). The summary (``summary.txt``) counts the cases
by status and gives each metric's range and the best case.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .catalog import read_catalog

MAX_CURVES = 12


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_") or "metric"


def metric_figure(df, metric: str, x: str, group: str | None, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ok = df[df["status"] == "completed"]
    groups = sorted(ok[group].dropna().unique()) if group else [None]
    if group and len(groups) > MAX_CURVES:       # samples, not a grid: colour by value
        sc = ax.scatter(ok[x], ok[metric], c=ok[group], cmap="viridis", s=20)
        fig.colorbar(sc, ax=ax, label=group)
    else:
        for g in groups:
            d = ok if g is None else ok[ok[group] == g]
            d = d.sort_values(x)
            ax.plot(d[x], d[metric], "o-", ms=4, label=None if g is None else f"{group} = {g:g}")
        if group:
            ax.legend(fontsize=8)
    ax.set_xlabel(x)
    ax.set_ylabel(metric)
    ax.grid(alpha=0.3)
    ax.set_title(f"{metric} vs {x}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def passfail_figure(df, x: str, y: str, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    kinds = [("pass", (df["status"] == "completed") & (df["passed"] == True), "tab:green", "o"),  # noqa: E712
             ("fail", (df["status"] == "completed") & (df["passed"] == False), "tab:red", "X"),  # noqa: E712
             ("not judged", (df["status"] == "completed") & df["passed"].isna(), "tab:gray", "o"),
             ("run failed", df["status"] != "completed", "black", "s")]
    for label, mask, colour, marker in kinds:
        d = df[mask.fillna(False).astype(bool)]
        if len(d):
            ax.scatter(d[x], d[y], c=colour, marker=marker, s=60, label=f"{label} ({len(d)})")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("pass / fail")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _num(v) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def summary_text(df, meta: dict) -> str:
    lines = [f"sweep {meta['sweep']}: {len(df)} cases"]
    counts = df["status"].value_counts()
    lines.append("status: " + ", ".join(f"{v} {k}" for k, v in counts.items()))
    judged = df["passed"].notna()
    if judged.any():
        lines.append(f"passed: {int((df['passed'] == True).sum())} of {int(judged.sum())}")  # noqa: E712
    params = meta["parameters"]
    for m in meta["metrics"]:
        v = df[m].to_numpy(dtype=float)
        if not np.isfinite(v).any():
            lines.append(f"{m}: no value")
            continue
        i = int(np.nanargmin(v))
        best = ", ".join(f"{p}={_num(df[p].iloc[i])}" for p in params)
        lines.append(f"{m}: {np.nanmin(v):.4g} .. {np.nanmax(v):.4g}; lowest at case "
                     f"{df['index'].iloc[i]} ({best})")
    for _, r in df[df["status"] != "completed"].iterrows():
        lines.append(f"case {r['index']} {r['status']}: {r['error']}")
    return "\n".join(lines)


def report(out_dir, fig_dir=None) -> str:
    """Write the figures and summary.txt of campaign ``out_dir``; returns the summary."""
    df, meta = read_catalog(out_dir)
    fig_dir = Path(fig_dir) if fig_dir else Path(out_dir) / "report"
    fig_dir.mkdir(parents=True, exist_ok=True)
    params = [p for p in meta["parameters"] if len(df)
              and df[p].map(lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)).all()]
    written = []
    if params:
        for m in meta["metrics"]:
            path = fig_dir / f"metric_{_slug(m)}.png"
            metric_figure(df, m, params[0], params[1] if len(params) > 1 else None, path)
            written.append(path)
    if len(params) >= 2:
        path = fig_dir / "passfail.png"
        passfail_figure(df, params[0], params[1], path)
        written.append(path)
    text = summary_text(df, meta)
    (fig_dir / "summary.txt").write_text(text + "\n")
    return text + "\n" + "\n".join(f"figure {p}" for p in written)
