"""Table `regime_map`: per method and criterion, the d/sigma_d below which the method is not trusted,
its MC interval, and the corresponding depths on the configured rig.

Input: results/regime/thresholds.parquet. Outputs: report/tables/regime_map.csv/.tex.
"""

from stereo_uq import io
from stereo_uq.labels import method_label
from stereo_uq.tables import write_table_files


def main(thresholds_path, csv_path, tex_path):
    thr, prov = io.read_table(thresholds_path, "regime")
    df = thr.assign(method=[method_label(m, v) for m, v in zip(thr["method"], thr["variant"])]).drop(columns=["variant"])
    df = df[["method", "criterion", "role", "limit", "threshold", "threshold_low", "threshold_high", "depth_m",
             "depth_low_m", "depth_high_m", "status"]]
    write_table_files(df, csv_path, tex_path,
                      "Trust thresholds: below d/sigma_d = threshold the criterion fails its limit (interval: the "
                      "metric moved by +-2 MC standard errors). Trust criteria: coverage and the Hellinger distance "
                      "to the exact distribution; KL(MC || method) on the declared estimand is reported. The verdict "
                      "row is the binding trust criterion. Depths for the configured rig and noise.",
                      "tab:stereo-uq-regime", prov, sources=[thresholds_path])


if "snakemake" in globals():
    main(snakemake.input.thresholds, snakemake.output.csv, snakemake.output.tex)
