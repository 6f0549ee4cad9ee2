"""Table `estimand_sensitivity`: the trust thresholds of a quick on-axis sweep for several d_min.

Input: results/regime/estimand_sensitivity.parquet. Outputs: report/tables/estimand_sensitivity.csv/.tex.
"""

from stereo_uq import io
from stereo_uq.labels import method_label
from stereo_uq.tables import write_table_files


def main(path, csv_path, tex_path):
    df, prov = io.read_table(path, "estimand_sensitivity")
    df = df.assign(method=[method_label(m, v) for m, v in zip(df["method"], df["variant"])])
    df = df[["d_min_px", "removed_fraction_max", "method", "criterion", "threshold", "threshold_low",
             "threshold_high", "depth_m", "status"]]
    write_table_files(df, csv_path, tex_path,
                      "How the trust thresholds (d/sigma_d) move with the declared estimand d > d_min: the same "
                      "quick on-axis sweep (same seeds) for each d_min; removed_fraction_max is the largest "
                      "fraction of samples the conditioning removed on the sweep.",
                      "tab:stereo-uq-estimand-sensitivity", prov, sources=[path])


if "snakemake" in globals():
    main(snakemake.input.sensitivity, snakemake.output.csv, snakemake.output.tex)
