"""Report figures from a recording and a scenario's ``plot:`` block (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path


def plot_recording(df, spec, path, title=None, units=None, notes=()):
    """One panel per ``spec.panels`` entry, shared time axis; saved as PNG at ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    units = units or {}
    if spec.window:
        df = df[(df["time"] >= spec.window[0]) & (df["time"] <= spec.window[1])]
    n = len(spec.panels)
    fig, axes = plt.subplots(n, 1, figsize=(10, 2.6 * n + 0.6), sharex=True, squeeze=False)
    t = df["time"].to_numpy()
    for ax, panel in zip(axes[:, 0], spec.panels):
        for sig in panel.signals:
            label = panel.labels.get(sig, sig)
            ax.plot(t, df[sig].to_numpy(), label=label, lw=1.0)
        if panel.error:
            a, b = panel.error
            ax.plot(t, (df[a] - df[b]).to_numpy(), label=panel.labels.get("error", f"{a} - {b}"),
                    lw=1.0, color="tab:red")
            ax.axhline(0.0, color="0.5", lw=0.5)
        unit = panel.ylabel or next((units.get(s) for s in panel.signals if units.get(s)), "")
        ax.set_ylabel(unit)
        if panel.title:
            ax.set_title(panel.title, loc="left", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    if notes:
        fig.text(0.01, 0.005, "   ".join(notes), fontsize=7, va="bottom")
    fig.tight_layout(rect=(0, 0.03 if notes else 0, 1, 1))
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
