"""Table `realdata_noise`: per scale, the matcher's disparity errors on the real pair.

Input: results/realdata/matches.parquet. Outputs: report/tables/realdata_noise.csv, .tex, .html;
caption workflow/report/table_realdata_noise.rst.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.realdata.stages import noise_table
from stereo_uq.report.realdata_tables import noise_view
from stereo_uq.report.tables import write_table_files


def main(matches_path, csv_path, tex_path, html_path, caption, log_path=None):
    log = setup_logging(log_path)
    matches, prov = io.read_table(matches_path, "realdata_matches")
    df = noise_table(matches)
    shown, cols, group = noise_view(df)
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-realdata-noise", prov,
                      sources=[matches_path], group=group, shown=shown, caption_html=caption["text"])
    log.info("wrote %s (%d scales)", csv_path, len(df))


if "snakemake" in globals():
    main(snakemake.input.matches, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.caption, snakemake.log[0])
