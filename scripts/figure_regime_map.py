"""Figure `regime_map`: the two trust criteria (Hellinger distance to the exact distribution, coverage)
against d / sigma_d, all rectified sweeps collapsed, with each method's threshold and interval marked.

Inputs: results/metrics/*.parquet, results/regime/thresholds.parquet.
Outputs: report/figures/regime_map.pdf/.png.
"""

import matplotlib.pyplot as plt

from stereo_uq import io, plotting

MARKERS = {"depth_m": "o", "sigma_px": "s", "baseline_m": "D", "focal_px": "^", "lateral_m": "v", "corr_u": "P"}


def main(metrics_paths, thresholds_path, pdf, png, coverage_min, hellinger_max):
    plotting.use_style()
    m = io.load_tables(metrics_paths, "metrics")
    m = m[m["geometry"] == "rectified"]
    thr, _ = io.read_table(thresholds_path, "regime")
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.2))
    level = float(m["coverage_level"].iloc[0])
    for ax, (col, se, lim, crit, label) in zip(axes, [
        ("hellinger_exact", "hellinger_exact_se", hellinger_max, "hellinger", "Hellinger distance to exact"),
        ("coverage", "coverage_se", coverage_min, "coverage", f"coverage of the {100 * level:.0f} % ellipsoid"),
    ]):
        for (method, variant), g in m.groupby(["method", "variant"], sort=False):
            c = plotting.method_colour(method)
            for sweep, gs in g.groupby("sweep"):
                ax.errorbar(gs["d_over_sigma_d"], gs[col], yerr=gs[se], ls="none", marker=MARKERS.get(sweep, "x"),
                            ms=3, color=c, alpha=0.8)
            t = thr[(thr["method"] == method) & (thr["variant"] == variant) & (thr["criterion"] == crit)].iloc[0]
            if t["status"].startswith("crossed"):
                ax.axvspan(t["threshold_low"], t["threshold_high"], color=c, alpha=0.15, lw=0)
                ax.axvline(t["threshold"], color=c, lw=1.0, ls=plotting.method_linestyle(method))
            ax.plot([], [], color=c, marker="o", ms=3, ls=plotting.method_linestyle(method),
                    label=plotting.method_label(method, variant))
        ax.axhline(lim, color="k", lw=0.8, ls=":")
        ax.set_xscale("log")
        if crit == "hellinger":
            ax.set_yscale("log")
        ax.set_xlabel(r"$d / \sigma_d$")
        ax.set_ylabel(label)
    for sweep, mk in MARKERS.items():
        if sweep in set(m["sweep"]):
            axes[1].plot([], [], "k", ls="none", marker=mk, ms=3, label=f"sweep: {sweep}")
    handles, labels = axes[1].get_legend_handles_labels()
    fig.suptitle(f"Regime map: trusted while Hellinger <= {hellinger_max:g} and coverage >= {coverage_min:g} "
                 "(vertical lines: thresholds, bands: intervals)", fontsize=8)
    fig.tight_layout(rect=(0, 0.14, 1, 1))
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=6)
    plotting.save_figure(fig, pdf, png)


if "snakemake" in globals():
    p = snakemake.params
    main(list(snakemake.input.metrics), snakemake.input.thresholds, snakemake.output.pdf, snakemake.output.png,
         p.coverage_min, p.hellinger_max)
