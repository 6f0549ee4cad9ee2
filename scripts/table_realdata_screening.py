"""Table `realdata_screening`: each sigma recipe fitted on one checkerboard half of the image and measured on
the other (held-out coverage of the linearised 95 % depth interval, its width, the share of matches kept).

Input: results/realdata/screening.parquet. Outputs: report/tables/realdata_screening.csv, .tex, .html;
caption workflow/report/table_realdata_screening.rst.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report.realdata_tables import screening_view
from stereo_uq.report.tables import write_table_files


def main(screening_path, csv_path, tex_path, html_path, caption, log_path=None):
    log = setup_logging(log_path)
    df, prov = io.read_table(screening_path, "realdata_screening")
    shown, cols, group = screening_view(df)
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-realdata-screening",
                      prov, sources=[screening_path], group=group, shown=shown, caption_html=caption["text"])
    log.info("wrote %s (%d rows)", csv_path, len(df))


if "snakemake" in globals():
    main(snakemake.input.screening, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.caption, snakemake.log[0])
