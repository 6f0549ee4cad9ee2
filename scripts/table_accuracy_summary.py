"""Table `accuracy_summary`: per method and d/sigma_d band of the depth sweeps, mean metrics with MC s.e.

Inputs: results/metrics/{depth sweeps}.parquet. Outputs: report/tables/accuracy_summary.csv/.tex.
"""

from stereo_uq import io
from stereo_uq.tables import accuracy_summary, write_table_files


def main(metrics_paths, csv_path, tex_path, provenance):
    df = accuracy_summary(io.load_tables(metrics_paths, "metrics"))
    write_table_files(
        df, csv_path, tex_path,
        "Accuracy per method and d/sigma_d band (depth sweep): depth error relative to MC in % of Z, "
        "sigma_Z ratio (method/MC), KL(MC || method) in nats on the declared estimand (for inverse depth: in its "
        "own coordinates), Hellinger distance to the exact distribution, coverage of the 95 % ellipsoid; "
        "mean over the band's points +- MC standard error.",
        "tab:stereo-uq-accuracy", provenance,
        pm={"depth error [%]": ("depth_err_pct", "depth_err_pct_se"), "σZ ratio": ("std_ratio_z", "std_ratio_z_se"),
            "KL [nats]": ("kl_nats", "kl_nats_se"), "Hellinger": ("hellinger", "hellinger_se"),
            "coverage": ("coverage", "coverage_se")},
        sources=metrics_paths)


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.csv, snakemake.output.tex, snakemake.params.provenance)
