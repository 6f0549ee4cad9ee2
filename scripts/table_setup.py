"""Table `setup`: every assumed parameter with its value and why.

Inputs: none (config). Outputs: report/tables/setup.csv, .tex, .html; caption workflow/report/table_setup.rst.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.report.setuptable import setup_table
from stereo_uq.report.tables import setup_view, write_table_files


def main(config, csv_path, tex_path, html_path, caption, log_path=None):
    log = setup_logging(log_path)
    df = setup_table(config)
    shown, cols, group = setup_view(df)
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-setup", config,
                      sources=["config"], group=group, long=True, shown=shown, caption_html=caption["text"])
    log.info("wrote %s (%d settings)", csv_path, len(df))


if "snakemake" in globals():
    main(snakemake.params.config, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.caption, snakemake.log[0])
