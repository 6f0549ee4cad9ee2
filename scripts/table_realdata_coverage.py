"""Table `realdata_coverage`: the coverage of each method's 95 % depth interval on the real matches.

Input: results/realdata/coverage.parquet. Outputs: report/tables/realdata_coverage.csv, .tex, .html;
caption workflow/report/table_realdata_coverage.rst.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report.realdata_tables import coverage_view
from stereo_uq.report.tables import write_table_files


def main(coverage_path, csv_path, tex_path, html_path, caption, log_path=None):
    log = setup_logging(log_path)
    df, prov = io.read_table(coverage_path, "realdata_coverage")
    df = df[["method", "sigma_choice", "scale", "coverage", "coverage_se", "matches", "sigma_d_px"]]
    shown, cols, group = coverage_view(df)
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-realdata-coverage",
                      prov, sources=[coverage_path], group=group, shown=shown, caption_html=caption["text"])
    log.info("wrote %s (%d rows)", csv_path, len(df))


if "snakemake" in globals():
    main(snakemake.input.coverage, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.caption, snakemake.log[0])
