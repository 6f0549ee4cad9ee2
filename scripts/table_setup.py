"""Table `setup`: every assumed parameter with its value and why.

Inputs: none (config). Outputs: report/tables/setup.csv, .tex, .html.
"""

from stereo_uq.tables import setup_table, setup_view, write_table_files


def main(config, csv_path, tex_path, html_path):
    df = setup_table(config)
    shown, cols, group = setup_view(df)
    write_table_files(df, csv_path, tex_path, html_path, cols,
                      "Experimental setup. Every value is an assumption: the chapter's own settings are not available.",
                      "tab:stereo-uq-setup", config, sources=["config"], group=group, long=True, shown=shown)


if "snakemake" in globals():
    main(snakemake.params.config, snakemake.output.csv, snakemake.output.tex, snakemake.output.html)
