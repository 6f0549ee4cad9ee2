"""Figure `realdata_reliability`: the reliability diagram of the real matches' linearised depth intervals,
held-out coverage against the nominal level, per sigma choice (fitted at 95 % on the other checkerboard half),
one panel per matcher mode at full resolution.

Input: results/realdata/reliability.parquet. Outputs: report/figures/realdata_reliability.pdf/.png.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting
from stereo_uq.report.realdata_tables import SCREENING_LABELS


def main(reliability_path, pdf, png, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df, _ = io.read_table(reliability_path, "realdata_reliability")
    scale = int(df["scale"].min())
    matchers = list(dict.fromkeys(df["matcher"]))
    fig, axes = plotting.subplots(1, len(matchers), aspect=0.5, sharey=True, squeeze=False)
    for ax, m in zip(axes[0], matchers):
        g = df[(df["matcher"] == m) & (df["scale"] == scale)]
        ax.plot([0.45, 1.0], [0.45, 1.0], color="k", lw=0.8, ls=(0, (4, 2)), label="nominal = observed")
        for k, (choice, h) in enumerate(g.groupby("sigma_choice", sort=False)):
            ax.errorbar(h["nominal_level"], h["coverage"], yerr=h["coverage_se"], marker="osD^"[k % 4], ms=3.5,
                        color=f"C{k}", label=SCREENING_LABELS.get(choice, choice))
        ax.set_xlabel("nominal level")
        ax.set_title(f"{m} matches, scale 1/{scale}", fontsize="small")
        ax.set_xlim(0.45, 1.0)
        ax.set_ylim(0.45, 1.0)
    axes[0, 0].set_ylabel("held-out coverage")
    plotting.legend_below(fig, ncol=3)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(snakemake.input.reliability, snakemake.output.pdf, snakemake.output.png, page=snakemake.params.page,
         log_path=snakemake.log[0])
