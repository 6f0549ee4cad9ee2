"""Table `calibration_rigs`: one rig's systematic error. Per pixel sigma and depth, over rigs: the systematic
depth error in units of the pixel-noise depth sigma, and the conditional coverage of the 95 % ellipsoid of the
pixel-noise-only and the ensemble regions (average over rigs with its standard error; the 5-95 % range of rigs,
with intervals, in the CSV).

Input: results/calibration/rigs.parquet. Outputs: report/tables/calibration_rigs.csv, .tex, .html;
caption workflow/report/table_calibration_rigs.rst.
"""

from stereo_uq.calibration.rigs import rig_summary
from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report.numfmt import interval, number, value_se
from stereo_uq.report.tables import Column, write_table_files


def _quantile(key):
    """A rig quantile with its 95 % distribution-free interval (one compact math expression in LaTeX)."""
    def cell(r, latex):
        if not latex:
            return interval(r[key], r[f"{key}_lo"], r[f"{key}_hi"], 2, False)
        v, lo, hi = (number(r[k], 2)[1:-1] for k in (key, f"{key}_lo", f"{key}_hi"))
        return f"${v}\\,[{lo},{hi}]$"

    return cell


def _mean(key):
    return lambda r, latex: value_se(r[key], r[f"{key}_se"], latex)


def main(rigs_path, csv_path, tex_path, html_path, caption, log_path=None):
    log = setup_logging(log_path)
    rigs, prov = io.read_table(rigs_path, "calibration_rigs")
    df = rig_summary(rigs)
    what = {"configured": "the assumed pixel noise", "matcher": "a sub-pixel matcher"}
    pairs = list(zip(df["sigma_choice"], df["sigma_px"]))
    df["heading"] = [f"{what.get(c, c)}, $\\sigma = {number(s, 3)[1:-1]}$ px" for c, s in pairs]
    df["heading_html"] = [f"{what.get(c, c)}, sigma = {number(s, 3, False)} px" for c, s in pairs]
    cols = [Column(r"$Z$ [m]", "Z [m]", lambda r, latex: number(r["depth_m"], 3, latex)),
            Column(r"$d/\sigma_d$", "d/sigma_d", lambda r, latex: number(r["d_over_sigma_d"], 3, latex)),
            Column(r"$|e|/\sigma_Z$", "|error|/sigma_Z median [95 % interval]", _quantile("abs_error_over_sigma_median")),
            Column(r"95\,\%", "95 % of rigs below [95 % interval]", _quantile("abs_error_over_sigma_q95")),
            Column("ell. pix.", "ellipsoid coverage, pixel noise only: mean", _mean("coverage_pixel_mean")),
            Column("ell. ens.", "ellipsoid coverage, ensemble: mean", _mean("coverage_ensemble_mean")),
            Column("int. pix.", "depth interval coverage, pixel noise only: mean", _mean("interval_coverage_pixel_mean")),
            Column("int. ens.", "depth interval coverage, ensemble: mean", _mean("interval_coverage_ensemble_mean"))]
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-calibration-rigs", prov,
                      sources=[rigs_path], group="heading", caption_html=caption["text"], colsep_pt=3.0)
    log.info("wrote %s (%d rows)", csv_path, len(df))


if "snakemake" in globals():
    main(snakemake.input.rigs, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.caption, snakemake.log[0])
