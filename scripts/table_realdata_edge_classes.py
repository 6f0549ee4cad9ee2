"""Table `realdata_edge_classes`: the real matches' disparity errors by their distance to the nearest depth edge
of the matcher's own map.

Input: results/realdata/edge_classes.parquet. Outputs: report/tables/realdata_edge_classes.csv, .tex, .html;
caption workflow/report/table_realdata_edge_classes.rst.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report.realdata_tables import edge_classes_view
from stereo_uq.report.tables import write_table_files


def main(classes_path, csv_path, tex_path, html_path, caption, log_path=None):
    log = setup_logging(log_path)
    df, prov = io.read_table(classes_path, "realdata_edge_classes")
    shown, cols, group = edge_classes_view(df)
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-realdata-edge-classes",
                      prov, sources=[classes_path], group=group, shown=shown, caption_html=caption["text"])
    log.info("wrote %s (%d rows)", csv_path, len(df))


if "snakemake" in globals():
    main(snakemake.input.edge_classes, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.caption, snakemake.log[0])
