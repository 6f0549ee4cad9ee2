"""Table `estimand_sensitivity`: the trust thresholds of a quick on-axis sweep for several d_min.

Input: results/regime/estimand_sensitivity.parquet. Outputs: report/tables/estimand_sensitivity.csv, .tex, .html.
"""

from stereo_uq import io
from stereo_uq.labels import method_label
from stereo_uq.tables import sensitivity_view, write_table_files


def main(path, csv_path, tex_path, html_path, focal_px, baseline_m):
    df, prov = io.read_table(path, "estimand_sensitivity")
    df = df.assign(method=[method_label(m, v) for m, v in zip(df["method"], df["variant"])])
    shown, cols, group = sensitivity_view(df, focal_px, baseline_m)
    write_table_files(df, csv_path, tex_path, html_path, cols,
                      "How the thresholds move with the declared estimand $d > d_{\\min}$: the same quick on-axis "
                      "sweep (same seeds) for each $d_{\\min}$. Verdict: the first trust criterion to fail, with "
                      "its interval; KL: the reported moment criterion, which depends on the estimand most.",
                      "tab:stereo-uq-estimand-sensitivity", prov, sources=[path], group=group, shown=shown,
                      caption_html="Trust thresholds (d/sigma_d) for several d_min of the declared estimand.")


if "snakemake" in globals():
    main(snakemake.input.sensitivity, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.focal_px, snakemake.params.baseline_m)
