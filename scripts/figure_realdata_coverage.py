"""Figure `realdata_coverage`: the coverage of each method's 95 % depth interval on the real matches, for
each sigma given to the methods (robust, std, calibrated) and the synthetic-Gaussian control, per scale.

Input: results/realdata/coverage.parquet. Outputs: report/figures/realdata_coverage.pdf/.png.
"""

import numpy as np

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.propagation.registry import method_info
from stereo_uq.report import plotting
from stereo_uq.report.realdata_tables import SIGMA_LABELS


def main(coverage_path, pdf, png, level, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df, _ = io.read_table(coverage_path, "realdata_coverage")
    scales = sorted(set(df["scale"]))
    methods = list(dict.fromkeys(df["method"]))
    choices = list(dict.fromkeys(df["sigma_choice"]))
    fig, axes = plotting.subplots(1, len(scales), aspect=0.6, sharey=True, squeeze=False)
    markers = dict(zip(choices, "osD^"))
    for ax, s in zip(axes[0], scales):
        for k, c in enumerate(choices):
            g = df[(df["scale"] == s) & (df["sigma_choice"] == c)].set_index("method").loc[methods]
            x = np.arange(len(methods)) + 0.15 * (k - (len(choices) - 1) / 2)
            ax.errorbar(x, g["coverage"], yerr=g["coverage_se"], marker=markers[c], ms=4, ls="none", color=f"C{k}",
                        label=SIGMA_LABELS.get(c, c))
        ax.axhline(level, color="k", lw=0.8, ls=(0, (4, 2)), label=f"nominal {level:g}")
        ax.set_xticks(range(len(methods)), [method_info(m).legend.replace(" ", "\n") for m in methods], fontsize="small")
        ax.set_title(f"scale 1/{s} ({int(df[df['scale'] == s]['matches'].iloc[0])} matches)", fontsize="small")
    axes[0, 0].set_ylabel(f"coverage ({100 * level:g} % interval)")
    plotting.legend_below(fig, ncol=2)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(snakemake.input.coverage, snakemake.output.pdf, snakemake.output.png, snakemake.params.level,
         page=snakemake.params.page, log_path=snakemake.log[0])
