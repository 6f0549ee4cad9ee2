"""Table `runtime`: microseconds per point per method (measured by the propagate jobs) and Monte Carlo
samples per second (from the montecarlo_shard jobs' benchmark files, including process start-up).

Inputs: results/propagated/*/*.parquet, results/scenes/*.parquet, MC shard benchmark TSVs.
Outputs: report/tables/runtime.csv, .tex, .html.
"""

from stereo_uq import io
from stereo_uq.numfmt import latex_escape
from stereo_uq.tables import machine_description, mc_benchmark_rows, runtime_table, runtime_view, write_table_files


def main(propagated_paths, scene_paths, bench_paths, samples, csv_path, tex_path, html_path):
    prop = io.load_tables(propagated_paths, "propagated")
    sizes = {s["scenario"].iloc[0]: len(s) for s in (io.read_table(p, "scene")[0] for p in scene_paths)}
    machine = machine_description()
    df = runtime_table(prop, mc_benchmark_rows(bench_paths, sizes, samples), machine)
    shown, cols, group = runtime_view(df)
    write_table_files(df, csv_path, tex_path, html_path, cols,
                      "Run time per point of each propagator (vectorised over the points of a scene) and Monte "
                      f"Carlo throughput, measured by the pipeline on {latex_escape(machine)}.",
                      "tab:stereo-uq-runtime", {"samples": samples}, sources=list(propagated_paths), shown=shown,
                      caption_html=f"Run time per point and Monte Carlo throughput on {machine}.")


if "snakemake" in globals():
    main(list(snakemake.input.propagated), list(snakemake.input.scenes), list(snakemake.input.bench),
         snakemake.params.samples, snakemake.output.csv, snakemake.output.tex, snakemake.output.html)
