"""Figure `regime_map`: the two trust criteria (Hellinger distance to the exact distribution, coverage)
against d / sigma_d, all rectified sweeps collapsed, with each method's threshold and interval marked.

Inputs: results/metrics/*.parquet, results/regime/thresholds.parquet.
Outputs: report/figures/regime_map.pdf/.png.
"""

import numpy as np
from matplotlib.lines import Line2D

from stereo_uq.core.joblog import setup_logging
from stereo_uq.evaluation.thresholds import CROSSED
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting

SWEEP_NAMES = {"depth_m": "depth", "sigma_px": "noise", "baseline_m": "baseline", "focal_px": "focal length",
               "lateral_m": "lateral position", "corr_u": "correlation"}
MARKERS = {"depth_m": "o", "sigma_px": "s", "baseline_m": "D", "focal_px": "^", "lateral_m": "v", "corr_u": "P"}


def main(metrics_paths, thresholds_path, pdf, png, coverage_min, hellinger_max, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    m = io.load_tables(metrics_paths, "metrics")
    m = m[m["geometry"] == "rectified"]
    thr, _ = io.read_table(thresholds_path, "regime")
    fig, axes = plotting.subplots(1, 2, aspect=0.72)
    level = float(m["coverage_level"].iloc[0])
    handles = []
    for ax, (col, se, lim, crit, label) in zip(axes, [
        ("hellinger_exact", "hellinger_exact_se", hellinger_max, "hellinger", "Hellinger to exact"),
        ("coverage", "coverage_se", coverage_min, "coverage", f"coverage ({100 * level:g} % ellipsoid)"),
    ]):
        for (method, variant), g in m.groupby(["method", "variant"], sort=False):
            c = plotting.method_colour(method)
            for sweep, gs in g.groupby("sweep"):
                y, e = gs[col].to_numpy(), gs[se].to_numpy()
                if crit == "hellinger":  # the informative range; the inverse-depth Gaussian's 1e-8 sits on the edge
                    lo = plotting.HELLINGER_YLIM[0]
                    below = y < lo
                    plotting.edge_markers(ax, gs["d_over_sigma_d"].to_numpy()[below], lo, "v", c)
                    e = plotting.log_errorbars(np.where(below, np.nan, y), e, lo)
                    y = np.where(below, np.nan, y)
                ax.errorbar(gs["d_over_sigma_d"], y, yerr=e, ls="none", marker=MARKERS.get(sweep, "x"),
                            ms=3, color=c, alpha=0.8)
            t = thr[(thr["method"] == method) & (thr["variant"] == variant) & (thr["criterion"] == crit)].iloc[0]
            if t["status"].startswith(CROSSED):
                ax.axvspan(t["threshold_low"], t["threshold_high"], color=c, alpha=0.15, lw=0)
                ax.axvline(t["threshold"], color=c, lw=1.0, ls=plotting.method_linestyle(method))
            if crit == "coverage":
                handles.append(Line2D([], [], color=c, marker="o", ms=3, ls=plotting.method_linestyle(method),
                                      label=plotting.short_label(method, variant)))
        ax.axhline(lim, color="k", lw=0.8, ls=":")
        ax.set_xscale("log")
        if crit == "hellinger":
            ax.set_yscale("log")
            ax.set_ylim(*plotting.HELLINGER_YLIM)
        ax.set_xlabel(r"$d / \sigma_d$")
        ax.set_ylabel(label)
    for sweep, mk in MARKERS.items():
        if sweep in set(m["sweep"]):
            handles.append(Line2D([], [], color="k", ls="none", marker=mk, ms=3,
                                  label=f"{SWEEP_NAMES.get(sweep, sweep)} sweep"))
    handles.append(plotting.off_scale_handle())
    plotting.legend_below(fig, handles, [h.get_label() for h in handles], ncol=4)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    p = snakemake.params
    main(list(snakemake.input.metrics), snakemake.input.thresholds, snakemake.output.pdf, snakemake.output.png,
         p.coverage_min, p.hellinger_max, page=snakemake.params.page,
         log_path=snakemake.log[0])
