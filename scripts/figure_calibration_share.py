"""Figure `calibration_share`: the share of var(Z) due to each calibration parameter against depth, for the
configured pixel noise (left) and a sub-pixel matcher's sigma (right); linearised, on-axis points.

Input: results/calibration/share.parquet. Outputs: report/figures/calibration_share.pdf/.png.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.propagation.calibrated import PARAMETERS
from stereo_uq.report import plotting

STYLES = {"focal": "-", "baseline": "--", "cx": ":", "cy": ":", "yaw": "-.", "pitch": (0, (1, 1))}


def main(share_path, pdf, png, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df, _ = io.read_table(share_path, "calibration_share")
    choices = list(dict.fromkeys(df["sigma_choice"]))
    fig, axes = plotting.subplots(1, len(choices), aspect=0.5, sharey=True, squeeze=False)
    for ax, choice in zip(axes[0], choices):
        g = df[df["sigma_choice"] == choice].sort_values("depth_m")
        ax.plot(g["depth_m"], g["calibration"], color="k", lw=1.6, label="all calibration parameters")
        for k, (name, _, _) in enumerate(PARAMETERS):
            if g[name].max() > 1e-4:
                ax.plot(g["depth_m"], g[name], color=f"C{k}", ls=STYLES[name], label=name)
        for lev in (0.1, 0.5):
            ax.axhline(lev, color="0.6", lw=0.6, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylim(1e-4, 1.0)
        ax.set_xlabel("depth $Z$ [m]")
        ax.set_title(f"{choice} pixel sigma ({g['sigma_px'].iloc[0]:.3g} px)", fontsize="small")
    axes[0, 0].set_ylabel("share of var($Z$)")
    plotting.legend_below(fig, ncol=4)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(snakemake.input.share, snakemake.output.pdf, snakemake.output.png, page=snakemake.params.page,
         log_path=snakemake.log[0])
