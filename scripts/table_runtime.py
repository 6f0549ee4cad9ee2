"""Table `runtime`: microseconds per point per method (measured by the propagate jobs) and Monte Carlo
samples per second (from the montecarlo_shard jobs' benchmark files, including process start-up).

Inputs: results/propagated/*/*.parquet, results/scenes/*.parquet, MC shard benchmark TSVs.
Outputs: report/tables/runtime.csv/.tex.
"""

import pandas as pd

from stereo_uq import io
from stereo_uq.tables import machine_description, runtime_table, write_table_files


def main(propagated_paths, scene_paths, bench_paths, samples, csv_path, tex_path):
    prop = io.load_tables(propagated_paths, "propagated")
    scenes = {s["scenario"].iloc[0]: len(s) for s in (io.read_table(p, "scene")[0] for p in scene_paths)}
    rows = []
    for path in bench_paths:  # results/benchmarks/montecarlo_shard/{scenario}/shard-{k}.tsv
        scenario = path.split("/")[-2]
        b = pd.read_csv(path, sep="\t")
        rows.append({"scenario": scenario, "s": float(b["s"].iloc[0]), "points": scenes[scenario]})
    bench = pd.DataFrame(rows)
    shards = bench.groupby("scenario").size()
    bench["samples"] = [r.points * samples[r.scenario] / shards[r.scenario] for r in bench.itertuples()]
    bench["points"] = bench["points"] / bench["scenario"].map(shards)
    df = runtime_table(prop, bench, machine_description())
    write_table_files(df, csv_path, tex_path, "Run time per point of each propagator and Monte Carlo throughput, "
                      "measured by the pipeline on this machine.", "tab:stereo-uq-runtime", {"samples": samples},
                      sources=list(propagated_paths))


if "snakemake" in globals():
    main(list(snakemake.input.propagated), list(snakemake.input.scenes), list(snakemake.input.bench),
         snakemake.params.samples, snakemake.output.csv, snakemake.output.tex)
