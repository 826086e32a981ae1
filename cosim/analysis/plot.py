"""Measured-vs-model figures (matplotlib, Agg backend, written to a PNG file)."""

from __future__ import annotations

import os

import numpy as np

from cosim.errors import UserError


def _pyplot():
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    return plt


FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp")


def check_plot_path(path: str, option: str = "--plot") -> None:
    """UserError unless ``path`` is a writable file name with an image suffix (.png, ...)."""
    from cosim.analysis.data import check_output_path
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    if ext not in FORMATS:
        raise UserError(f"unsupported figure format {('.' + ext) if ext else '(no suffix)'}; "
                        f"expected one of {', '.join('.' + f for f in FORMATS)}",
                        f"{option} {path}")
    check_output_path(path, option)


def _save(fig, path: str) -> str:
    d = os.path.dirname(os.path.abspath(path))
    try:
        if not os.path.isdir(d):
            raise UserError("directory for the plot does not exist", path)
        try:
            fig.savefig(path, dpi=110)
        except (OSError, ValueError) as exc:
            raise UserError(f"cannot write the figure: {exc}", path) from None
    finally:
        _pyplot().close(fig)
    return path


def measured_vs_model(path: str, x: np.ndarray, panels: list[dict], title: str = "",
                      xlabel: str = "time [s]", split: float | None = None) -> str:
    """One panel per dict ``{"ylabel", "measured", "model", "label"}`` sharing ``x``.

    ``split``: x value of the identification/validation boundary (a dashed line).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 2.8 * len(panels) + 0.6),
                             sharex=True, squeeze=False)
    for ax, p in zip(axes[:, 0], panels):
        ax.plot(x, p["measured"], ".", ms=2, color="0.5", label="measured")
        ax.plot(x, p["model"], "-", lw=1.2, color="C0", label=p.get("label", "model"))
        if split is not None:
            ax.axvline(split, ls="--", color="k", lw=0.8)
        ax.set_ylabel(p.get("ylabel", ""))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel(xlabel)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def scatter_fit(path: str, x: np.ndarray, y: np.ndarray, y_fit: np.ndarray,
                xlabel: str, ylabel: str, title: str = "") -> str:
    """Data points, fitted line and residuals below (for calibrations)."""
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True,
                                 gridspec_kw={"height_ratios": [3, 1]})
    order = np.argsort(x)
    a1.plot(x, y, "o", label="measured")
    a1.plot(x[order], y_fit[order], "-", label="fit")
    a1.set_ylabel(ylabel)
    a1.legend()
    a1.grid(True, alpha=0.3)
    a2.plot(x, y - y_fit, "o")
    a2.axhline(0, color="k", lw=0.8)
    a2.set_ylabel("residual")
    a2.set_xlabel(xlabel)
    a2.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)
