"""Table `accuracy_summary`: per method and d/sigma_d band of the depth sweeps, mean metrics with MC s.e.

Inputs: results/metrics/{depth sweeps}.parquet. Outputs: report/tables/accuracy_summary.csv, .tex, .html;
caption workflow/report/table_accuracy_summary.rst.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report.tables import accuracy_summary, accuracy_view, write_table_files


def main(metrics_paths, csv_path, tex_path, html_path, provenance, caption, log_path=None):
    log = setup_logging(log_path)
    df = accuracy_summary(io.load_tables(metrics_paths, "metrics"))
    shown, cols, group = accuracy_view(df)
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-accuracy", provenance,
                      sources=metrics_paths, group=group, shown=shown, caption_html=caption["text"])
    log.info("wrote %s (%d rows)", csv_path, len(df))


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.provenance, snakemake.params.caption, snakemake.log[0])
