"""Table `calibration_share`: per pixel sigma (the configured one and a sub-pixel matcher's), the share of
var(Z) the calibration uncertainty causes at a few depths, and the depths where it crosses 10 % and 50 %.

Input: results/calibration/share.parquet. Outputs: report/tables/calibration_share.csv, .tex, .html;
caption workflow/report/table_calibration_share.rst.
"""

from stereo_uq.calibration.share import SHARE_DEPTHS_M as DEPTHS
from stereo_uq.calibration.share import share_summary
from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report.numfmt import number
from stereo_uq.report.tables import Column, write_table_files


def _where(r, lev, latex):
    side, z, t = r[f"side_{lev}pct"], r[f"depth_{lev}pct_m"], r[f"d_over_sigma_d_{lev}pct"]
    if side in ("every depth", "no depth"):
        return side
    if latex:
        return f"$Z {'<' if side == 'below' else '>'} {number(z, 3)[1:-1]}$ m (${number(t, 3)[1:-1]}$)"
    return f"Z {'<' if side == 'below' else '>'} {number(z, 3, False)} m ({number(t, 3, False)})"


def main(share_path, csv_path, tex_path, html_path, caption, log_path=None):
    log = setup_logging(log_path)
    share, prov = io.read_table(share_path, "calibration_share")
    df = share_summary(share)
    cols = [Column("Noise", "noise", lambda r, latex: r["sigma_choice"], "l"),
            Column(r"$\sigma$ [px]", "sigma [px]", lambda r, latex: number(r["sigma_px"], 3, latex))]
    cols += [Column(f"{z:g} m", f"Z = {z:g} m", lambda r, latex, z=z: number(r[f"share_at_{z:g}m"], 2, latex))
             for z in DEPTHS]
    cols += [Column(r"$>10\,\%$ ($d/\sigma_d$)", "> 10 % where (d/sigma_d)", lambda r, latex: _where(r, 10, latex), "l"),
             Column(r"$>50\,\%$ ($d/\sigma_d$)", "> 50 % where", lambda r, latex: _where(r, 50, latex), "l")]
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-calibration-share", prov,
                      sources=[share_path], caption_html=caption["text"])
    log.info("wrote %s (%d rows)", csv_path, len(df))


if "snakemake" in globals():
    main(snakemake.input.share, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.caption, snakemake.log[0])
