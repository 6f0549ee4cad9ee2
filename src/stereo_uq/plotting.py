"""Shared figure conventions: one style file, one colour and label per method, PDF + PNG output."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .io import atomic_path  # noqa: E402
from .labels import METHOD_LABELS, method_label  # noqa: E402,F401

__all__ = ["STYLE", "METHOD_COLOURS", "METHOD_LABELS", "MC_COLOUR", "use_style", "save_figure",
           "method_colour", "method_label", "method_linestyle", "method_marker", "METHOD_LINESTYLES", "METHOD_MARKERS", "ellipse_points", "method_series", "unstable_legend_handle", "sweep_figure", "kl_and_coverage_figure"]

STYLE = Path(__file__).with_name("stereo_uq.mplstyle")
MC_COLOUR = "0.25"
METHOD_COLOURS = {
    "linearised": "#d95f02",
    "unscented": "#1b9e77",
    "second_order": "#7570b3",
    "cubature": "#e7298a",
    "gauss_hermite": "#66a61e",
    "inverse_depth": "#a6761d",
}


#: Line styles and markers so that methods differ in greyscale too, not only in colour.
METHOD_LINESTYLES = {"linearised": "-", "unscented": "--", "second_order": "-.", "cubature": ":",
                     "gauss_hermite": (0, (5, 1, 1, 1)), "inverse_depth": (0, (1, 1))}
METHOD_MARKERS = {"linearised": "o", "unscented": "s", "second_order": "^", "cubature": "D", "gauss_hermite": "v",
                  "inverse_depth": "P"}


def method_linestyle(method: str):
    return METHOD_LINESTYLES.get(method, "-")


def method_marker(method: str) -> str:
    return METHOD_MARKERS.get(method, "o")


def use_style():
    plt.style.use(STYLE)


def method_colour(method: str) -> str:
    return METHOD_COLOURS.get(method, "0.5")


def save_figure(fig, pdf_path, png_path=None):
    """Save ``fig`` as vector PDF and PNG (atomically), then close it."""
    png_path = png_path or str(Path(pdf_path).with_suffix(".png"))
    for path, fmt in ((pdf_path, "pdf"), (png_path, "png")):
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=fmt)
    plt.close(fig)


def ellipse_points(mean2, cov2, r2: float, n: int = 200) -> np.ndarray:
    """Boundary ``(n, 2)`` of ``{x: (x - m)^T C^-1 (x - m) = r2}`` for a 2-D mean and covariance."""
    w, V = np.linalg.eigh(np.asarray(cov2, dtype=float))
    t = np.linspace(0, 2 * np.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)], axis=1)
    return np.asarray(mean2) + (circle * np.sqrt(r2 * np.clip(w, 0, None))) @ V.T


def method_series(ax, df, x: str, y: str, yerr: str | None = None, *, scale: float = 1.0,
                  mark_unstable: bool = True, **kw):
    """One errorbar series per (method, variant) of a metrics table, sorted by ``x``.

    Points flagged ``moments_unstable`` (MC variance not converged) are drawn
    with hollow markers; their values are not trustworthy ground truth.
    """
    for (method, variant), g in df.groupby(["method", "variant"], sort=False):
        g = g.sort_values(x)
        if not g[y].notna().any():  # the metric does not apply to this method (e.g. Cartesian units)
            continue
        c = method_colour(method)
        err = None if yerr is None else scale * g[yerr].to_numpy()
        ax.errorbar(g[x], scale * g[y], yerr=err, color=c, marker=method_marker(method), ms=3.5,
                    ls=method_linestyle(method), label=method_label(method, variant), **kw)
        if mark_unstable and "moments_unstable" in g and g["moments_unstable"].any():
            u = g[g["moments_unstable"]]
            ax.plot(u[x], scale * u[y], "o", ms=7, mfc="white", mec=c, mew=1.2, zorder=5)


def unstable_legend_handle():
    from matplotlib.lines import Line2D

    return Line2D([], [], ls="none", marker="o", ms=7, mfc="white", mec="0.3", label="MC moments unstable")


def sweep_figure(df, x: str, xlabel: str, panels, *, logx: bool = True, title: str | None = None,
                 figsize=(7.0, 2.9)):
    """A row of panels, each one metric of every method against the swept variable.

    Parameters
    ----------
    df : pandas.DataFrame
        A metrics table (rows: point x method).
    x : str
        Column on the x axis.
    panels : list of dict
        Each with ``y`` (column), ``ylabel``; optional ``yerr`` (column),
        ``yscale`` ("linear", "log", "symlog"), ``ref`` (horizontal reference
        line value), ``ref_label``, ``scale`` (multiplier, e.g. 100 for %),
        ``mark_unstable`` (hollow markers where MC moments are unstable; False
        for sample-based metrics such as coverage), ``representation`` (draw only
        the rows of that representation, e.g. "cartesian" for a metric in
        Cartesian coordinates).

    Returns
    -------
    fig, axes
    """
    fig, axes = plt.subplots(1, len(panels), figsize=figsize)
    axes = np.atleast_1d(axes)
    for ax, p in zip(axes, panels):
        rows = df if "representation" not in p else df[df["representation"] == p["representation"]]
        method_series(ax, rows, x, p["y"], p.get("yerr"), scale=p.get("scale", 1.0),
                      mark_unstable=p.get("mark_unstable", True))
        if "ref" in p:
            ax.axhline(p["ref"], color="k", lw=0.8, ls="--", label=p.get("ref_label"))
        if logx:
            ax.set_xscale("log")
        ys = p.get("yscale", "linear")
        if ys == "symlog":
            ax.set_yscale("symlog", linthresh=p.get("linthresh", 1e-3))
        else:
            ax.set_yscale(ys)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(p["ylabel"])
    handles, labels = axes[0].get_legend_handles_labels()
    if "moments_unstable" in df and df["moments_unstable"].any():
        handles.append(unstable_legend_handle())
        labels.append("MC moments unstable")
    axes[-1].legend(handles, labels, loc="best", fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig, axes


def kl_and_coverage_figure(df, x: str, xlabel: str, what: str):
    """The two-panel 'trust criteria vs ``x``' figure used by the noise and baseline sweeps: the Hellinger
    distance to the exact distribution and the coverage of the ellipsoid."""
    z = df["z_true_m"].iloc[0]
    level = float(df["coverage_level"].iloc[0])
    return sweep_figure(df, x, xlabel, [
        dict(y="hellinger_exact", yerr="hellinger_exact_se", ylabel="Hellinger distance to exact", yscale="log",
             mark_unstable=False),
        dict(y="coverage", yerr="coverage_se", ylabel=f"coverage of the {100 * level:.0f} % ellipsoid",
             ref=level, mark_unstable=False),
    ], title=f"Effect of {what} at Z = {z:.3g} m (error bars: MC standard error)")
