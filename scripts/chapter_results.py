"""Rule `chapter_results`: the LaTeX fragment report/chapter3_results.tex for the thesis.

Inputs: results/regime/thresholds.parquet, the depth sweep's metrics and MC moments, every figure
and table (so that the fragment is written after them). Output: report/chapter3_results.tex.
"""

from pathlib import Path

from stereo_uq import io, plotting
from stereo_uq.chapter import key_numbers, results_fragment, rst_to_text
from stereo_uq.io import atomic_path


def main(thresholds_path, metrics_paths, mc_paths, out_path, figures, captions, tables, settings):
    thr, _ = io.read_table(thresholds_path, "regime")
    metrics = plotting.load_tables(metrics_paths, "metrics")
    mc = plotting.load_tables(mc_paths, "montecarlo")
    macros = key_numbers(thr, metrics, mc, settings)
    summary = (
        "With the assumed rig ($f = \\SUQFocalPx$~px, $b = \\SUQBaselineM$~m) and pixel noise "
        "($\\sigma = \\SUQSigmaPx$~px), \\SUQSamples{} Monte Carlo samples per point show that the "
        "linearised 95~\\% ellipsoid covers fewer than \\SUQTrustCoverageMin{} of the samples beyond "
        "\\SUQLinCoverageDepthM~m ($d/\\sigma_d < \\SUQLinCoverageDsd$), the unscented one beyond "
        "\\SUQUTCoverageDepthM~m. The Monte Carlo depth bias is \\SUQSibleyRatio{} $\\pm$ \\SUQSibleyRatioSE{} "
        "times Sibley's $Z\\sigma_d^2/d^2$ where $d/\\sigma_d > 10$."
    )
    text = results_fragment(macros, [(n, rst_to_text(captions[n])) for n in figures], tables, summary)
    with atomic_path(out_path) as tmp:
        Path(tmp).write_text(text)


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.input.thresholds, list(snakemake.input.metrics), list(snakemake.input.mc), snakemake.output.tex,
         p.figures, p.captions, p.tables, p.settings)
