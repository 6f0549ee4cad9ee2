"""Table `runtime`: microseconds per point of each method, timed here on one vectorised call over a
batch of points (report.runtime_batch_points, the depth sweep's points repeated), and Monte Carlo
samples per second (from the montecarlo_shard jobs' benchmark files, including process start-up).

Inputs: the depth sweep's scene, results/scenes/*.parquet, MC shard benchmark TSVs.
Outputs: report/tables/runtime.csv, .tex, .html; caption workflow/report/table_runtime.rst.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.stages import runtime_benchmark
from stereo_uq.report.numfmt import latex_escape
from stereo_uq.report.tables import machine_description, mc_benchmark_rows, runtime_table, runtime_view, write_table_files


def main(timing_scene_path, scene_paths, bench_paths, samples, methods, batch_points, csv_path, tex_path, html_path,
         caption, log_path=None):
    log = setup_logging(log_path)
    scene, _ = io.read_table(timing_scene_path, "scene")
    timings = runtime_benchmark(scene, methods, batch_points)
    sizes = {s["scenario"].iloc[0]: len(s) for s in (io.read_table(p, "scene")[0] for p in scene_paths)}
    machine = machine_description()
    df = runtime_table(timings, mc_benchmark_rows(bench_paths, sizes, samples), machine)
    shown, cols, group = runtime_view(df)
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-runtime",
                      {"samples": samples, "batch_points": batch_points}, sources=[timing_scene_path], shown=shown,
                      note=f"Machine: {latex_escape(machine)}.", caption_html=f"{caption['text']} Machine: {machine}.")
    log.info("wrote %s (%d rows) on %s", csv_path, len(df), machine)


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.input.timing_scene, list(snakemake.input.scenes), list(snakemake.input.bench), p.samples,
         dict(p.methods), p.batch_points, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         p.caption, snakemake.log[0])
