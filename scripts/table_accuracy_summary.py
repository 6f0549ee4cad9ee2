"""Table `accuracy_summary`: per method and d/sigma_d band of the depth sweeps, mean metrics with MC s.e.

Inputs: results/metrics/{depth sweeps}.parquet. Outputs: report/tables/accuracy_summary.csv, .tex, .html.
"""

from stereo_uq import io
from stereo_uq.tables import accuracy_summary, accuracy_view, write_table_files


def main(metrics_paths, csv_path, tex_path, html_path, provenance):
    df = accuracy_summary(io.load_tables(metrics_paths, "metrics"))
    shown, cols, group = accuracy_view(df)
    level = f"{100 * provenance['metrics']['coverage_level']:g}"
    write_table_files(
        df, csv_path, tex_path, html_path, cols,
        "Accuracy per method and $d/\\sigma_d$ band of the depth sweep: the depth error, the method's mean depth "
        "minus the Monte Carlo mean in \\% of $Z$, its $\\sigma_Z$ over the Monte Carlo one, the Hellinger distance of "
        "its Gaussian "
        f"to the exact distribution, and the coverage of its {level}~\\% ellipsoid; means over the band's points, "
        "the Monte Carlo standard error of the last digits in parentheses (none: exact to the digits shown; -- where "
        "a quantity does not apply: "
        "the Cartesian moments of the inverse-depth Gaussian do not exist).",
        "tab:stereo-uq-accuracy", provenance, sources=metrics_paths, group=group, shown=shown,
        caption_html=f"Accuracy per method and d/sigma_d band (depth sweep); coverage of the {level} % ellipsoid; "
                     "MC standard error of the last digits in parentheses.")


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.provenance)
