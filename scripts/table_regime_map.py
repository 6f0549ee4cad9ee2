"""Table `regime_map`: per method and criterion, the d/sigma_d below which the method is not trusted,
its interval, and the corresponding depths on the configured rig.

Input: results/regime/thresholds.parquet. Outputs: report/tables/regime_map.csv, .tex, .html;
caption workflow/report/table_regime_map.rst.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report.labels import method_label
from stereo_uq.report.tables import regime_view, write_table_files


def main(thresholds_path, csv_path, tex_path, html_path, caption, log_path=None):
    log = setup_logging(log_path)
    thr, prov = io.read_table(thresholds_path, "regime")
    df = thr.assign(method=[method_label(m, v) for m, v in zip(thr["method"], thr["variant"])]).drop(columns=["variant"])
    df = df[["method", "criterion", "role", "limit", "threshold", "threshold_low", "threshold_high", "depth_m",
             "depth_low_m", "depth_high_m", "status"]]
    shown, cols, group = regime_view(df)
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-regime", prov,
                      sources=[thresholds_path], group=group, shown=shown, caption_html=caption["text"])
    log.info("wrote %s (%d rows)", csv_path, len(df))


if "snakemake" in globals():
    main(snakemake.input.thresholds, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.caption, snakemake.log[0])
