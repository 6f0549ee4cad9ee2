"""Figure `calibration_rigs`: one rig's systematic error. Top: the systematic depth error of the noise-free
point over rigs, in units of the pixel-noise depth sigma (median and 5-95 % of rigs). Bottom: the
conditional coverage of the 95 % ellipsoid given one rig (5-95 % of rigs, band) and its average over rigs
(line), for the pixel-noise-only and the ensemble region; per pixel sigma choice (columns).

Input: results/calibration/rigs.parquet. Outputs: report/figures/calibration_rigs.pdf/.png.
"""

from matplotlib.ticker import NullFormatter

from stereo_uq.calibration.rigs import rig_summary
from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting

REGIONS = {"pixel": ("pixel noise only", "C3"), "ensemble": ("with calibration (ensemble)", "C0")}


def main(rigs_path, pdf, png, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df, _ = io.read_table(rigs_path, "calibration_rigs")
    s = rig_summary(df)
    choices = list(dict.fromkeys(s["sigma_choice"]))
    fig, axes = plotting.subplots(2, len(choices), aspect=0.8, sharex=True, sharey="row", squeeze=False)
    level = float(s["coverage_level"].iloc[0])
    for c, choice in enumerate(choices):
        g = s[s["sigma_choice"] == choice].sort_values("depth_m")
        z = g["depth_m"]
        ax = axes[0, c]
        ax.plot(z, g["abs_error_over_sigma_median"], color="k", marker="o", ms=3, label="median over rigs")
        ax.plot(z, g["abs_error_over_sigma_q95"], color="k", ls="--", marker="^", ms=3, label="95 % of rigs below")
        ax.set_yscale("log")
        ax.set_title(f"{choice} pixel sigma ({g['sigma_px'].iloc[0]:.3g} px), {int(g['rigs'].iloc[0])} rigs",
                     fontsize="small")
        ax = axes[1, c]
        for region, (label, colour) in REGIONS.items():
            ax.fill_between(z, g[f"coverage_{region}_q05"], g[f"coverage_{region}_q95"], color=colour, alpha=0.25,
                            lw=0, label=f"{label}: 5-95 % of rigs")
            ax.plot(z, g[f"coverage_{region}_mean"], color=colour, marker="o", ms=3, label=f"{label}: average")
        ax.axhline(level, color="0.4", lw=0.7, ls=":")
        ax.set_xscale("log")
        ax.set_xticks(z.to_numpy(), [f"{v:g}" for v in z])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("depth $Z$ [m]")
    axes[0, 0].set_ylabel(r"$|e_Z| / \sigma_Z$")
    axes[1, 0].set_ylabel(f"{100 * level:.0f} % ellipsoid coverage")
    fig.align_ylabels(axes[:, 0])
    plotting.legend_below(fig, ncol=2)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(snakemake.input.rigs, snakemake.output.pdf, snakemake.output.png, page=snakemake.params.page,
         log_path=snakemake.log[0])
