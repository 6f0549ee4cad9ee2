"""Table `regime_map`: per method and criterion, the d/sigma_d below which the method is not trusted,
its interval, and the corresponding depths on the configured rig.

Input: results/regime/thresholds.parquet. Outputs: report/tables/regime_map.csv, .tex, .html.
"""

from stereo_uq import io
from stereo_uq.labels import method_label
from stereo_uq.tables import regime_view, write_table_files


def main(thresholds_path, csv_path, tex_path, html_path):
    thr, prov = io.read_table(thresholds_path, "regime")
    df = thr.assign(method=[method_label(m, v) for m, v in zip(thr["method"], thr["variant"])]).drop(columns=["variant"])
    df = df[["method", "criterion", "role", "limit", "threshold", "threshold_low", "threshold_high", "depth_m",
             "depth_low_m", "depth_high_m", "status"]]
    shown, cols, group = regime_view(df)
    write_table_files(df, csv_path, tex_path, html_path, cols,
                      "Trust thresholds on the depth sweep: below $d/\\sigma_d$ = threshold the criterion fails its "
                      "limit; the interval is where the metric moved by two Monte Carlo standard errors crosses it. "
                      "Trust criteria: coverage of the ellipsoid and the Hellinger distance to the exact "
                      "distribution; KL(MC $\\|$ method) on the declared estimand is reported. The verdict is the "
                      "first trust criterion to fail. Depths for the configured rig and noise.",
                      "tab:stereo-uq-regime", prov, sources=[thresholds_path], group=group, shown=shown,
                      caption_html="Trust thresholds on the depth sweep (d/sigma_d and depth, with intervals).")


if "snakemake" in globals():
    main(snakemake.input.thresholds, snakemake.output.csv, snakemake.output.tex, snakemake.output.html)
