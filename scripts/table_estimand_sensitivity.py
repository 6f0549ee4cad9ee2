"""Table `estimand_sensitivity`: the trust thresholds of a quick on-axis sweep for several d_min.

Input: results/regime/estimand_sensitivity.parquet. Outputs: report/tables/estimand_sensitivity.csv, .tex,
.html; caption workflow/report/table_estimand_sensitivity.rst.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report.labels import method_label
from stereo_uq.report.tables import sensitivity_view, write_table_files


def main(path, csv_path, tex_path, html_path, focal_px, baseline_m, caption, log_path=None):
    log = setup_logging(log_path)
    df, prov = io.read_table(path, "estimand_sensitivity")
    df = df.assign(method=[method_label(m, v) for m, v in zip(df["method"], df["variant"])])
    shown, cols, group = sensitivity_view(df, focal_px, baseline_m)
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-estimand-sensitivity",
                      prov, sources=[path], group=group, shown=shown, caption_html=caption["text"])
    log.info("wrote %s (%d rows)", csv_path, len(df))


if "snakemake" in globals():
    main(snakemake.input.sensitivity, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.focal_px, snakemake.params.baseline_m, snakemake.params.caption, snakemake.log[0])
