"""Figure `realdata_screening`: held-out coverage of the linearised 95 % depth interval against its median
width, per sigma choice, for every matcher mode and scale (the price of honesty in width).

Input: results/realdata/screening.parquet. Outputs: report/figures/realdata_screening.pdf/.png.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting
from stereo_uq.report.realdata_tables import SCREENING_LABELS


def main(screening_path, pdf, png, level, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df, _ = io.read_table(screening_path, "realdata_screening")
    matchers = list(dict.fromkeys(df["matcher"]))
    fig, axes = plotting.subplots(1, len(matchers), aspect=0.5, sharey=True, squeeze=False)
    for ax, m in zip(axes[0], matchers):
        for k, (choice, g) in enumerate(df[df["matcher"] == m].groupby("sigma_choice", sort=False)):
            ax.errorbar(1e3 * g["median_width_m"], g["coverage"], yerr=g["coverage_se"], marker="osD^"[k % 4], ms=3.5,
                        ls="none", color=f"C{k}", label=SCREENING_LABELS.get(choice, choice))
            for r in g.itertuples():
                ax.annotate(f"1/{r.scale}", (1e3 * r.median_width_m, r.coverage), fontsize="x-small",
                            xytext=(3, -3), textcoords="offset points")
        ax.axhline(level, color="k", lw=0.8, ls=(0, (4, 2)), label=f"nominal {level:g}")
        ax.set_xscale("log")
        ax.set_xlabel("median interval width [mm]")
        ax.set_title(f"{m} matches", fontsize="small")
    axes[0, 0].set_ylabel("held-out coverage")
    plotting.legend_below(fig, ncol=3)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(snakemake.input.screening, snakemake.output.pdf, snakemake.output.png, snakemake.params.level,
         page=snakemake.params.page, log_path=snakemake.log[0])
