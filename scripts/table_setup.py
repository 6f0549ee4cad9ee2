"""Table `setup`: every assumed parameter with its value and why.

Inputs: none (config). Outputs: report/tables/setup.csv, report/tables/setup.tex.
"""

from stereo_uq.tables import setup_table, write_table_files


def main(config, csv_path, tex_path):
    df = setup_table(config)
    write_table_files(df, csv_path, tex_path,
                      "Experimental setup. Every value is an assumption: the chapter's own settings are not available.",
                      "tab:stereo-uq-setup", config, sources=["config"], column_format="p{2.1cm}p{3.3cm}p{2.6cm}lp{5.2cm}")


if "snakemake" in globals():
    main(snakemake.params.config, snakemake.output.csv, snakemake.output.tex)
