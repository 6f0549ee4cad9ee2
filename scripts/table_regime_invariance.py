"""Table `regime_invariance`: per quantity the shipped curves ignore or tabulate, the largest shift of any trust
threshold k (over the criteria and the limits of stereo_uq.trust.curve_study.INVARIANCE_LIMITS) per method, in per cent,
beside the Monte Carlo half-interval of the thresholds.

Input: results/regime/invariance.parquet. Outputs: report/tables/regime_invariance.csv, .tex, .html;
caption workflow/report/table_regime_invariance.rst.
"""

import numpy as np
import pandas as pd

from stereo_uq.core.joblog import setup_logging
from stereo_uq.geometry.noise import NoiseModel
from stereo_uq.pipeline import store as io
from stereo_uq.propagation.registry import COST_ORDER, REGISTRY
from stereo_uq.report.numfmt import latex_escape
from stereo_uq.report.tables import Column, write_table_files

#: The methods and their column headings (the caption spells them out).
METHODS = {m: REGISTRY[m].abbrev for m in (*COST_ORDER, "inverse_depth")}


def summary(inv: pd.DataFrame) -> pd.DataFrame:
    """One row per quantity and value: the largest |shift| (%) per method and the largest MC half-interval (%)."""
    rows = []
    for (q, v, t), g in inv.groupby(["quantity", "value", "treatment"], sort=False, dropna=False):
        row = {"quantity": q, "value": v, "treatment": t, "mc_interval_pct": 100 * g["interval_rel"].max()}
        for m in METHODS:
            s = g.loc[g["method"] == m, "shift_rel"].abs()
            row[f"shift_pct_{m}"] = 100 * s.max() if s.notna().any() else np.nan
        rows.append(row)
    return pd.DataFrame(rows)


#: What a reader sees of each quantity: LaTeX and plain text.
SYMBOLS = {"corr_v": (r"$\rho_v$", "corr_v"), "corr_u": (r"$\rho_u$", "corr_u"),
           "sigma_v/sigma_u": (r"$\sigma_v/\sigma_u$", "sigma_v/sigma_u"),
           "d_min/sigma_d": (r"$d_{\min}/\sigma_d$", "d_min/sigma_d"),
           "sigma_cx/sigma_d": (r"$\sigma_{c_x}/\sigma_d$", "sigma_cx/sigma_d"),
           "sigma_cx/sigma_d, twin sets": (r"$\sigma_{c_x}/\sigma_d$, twin sets", "sigma_cx/sigma_d, twin sets"),
           "calibration bounds, f sigma_yaw/sigma_d": (r"rig bounds, $f\sigma_\psi/\sigma_d$",
                                                       "rig bounds, f sigma_yaw/sigma_d"),
           "sigma_b/b for sigma_f/f": (r"$\sigma_b/b$ for $\sigma_f/f$", "sigma_b/b for sigma_f/f")}
SHORT = {"exact (in distribution)": "in distribution", "Monte Carlo floor": "MC floor"}


def _quantity(r, latex):
    q, v = r["quantity"], r["value"]
    if q == "seed":
        return "another seed"
    if q.startswith("noise_model="):
        text = NoiseModel.from_key(q.split("=", 1)[1]).describe()
        return latex_escape(text).replace("x10", r"$\times$10") if latex else text
    sym = SYMBOLS.get(q, (latex_escape(q), q))[0 if latex else 1]
    return f"{sym} = {v:g}" if np.isfinite(v) else sym


def _pct(col):
    return lambda r, latex: "--" if not np.isfinite(r[col]) else f"{r[col]:.1f}"


def main(inv_path, csv_path, tex_path, html_path, caption, log_path=None):
    log = setup_logging(log_path)
    inv, prov = io.read_table(inv_path, "regime_invariance")
    df = summary(inv)

    cols = [Column("Quantity", "quantity", _quantity, "l"),
            Column("Treatment", "treatment", lambda r, latex: SHORT.get(r["treatment"], r["treatment"]), "l")]
    cols += [Column(h, f"{m} max |shift| %", _pct(f"shift_pct_{m}")) for m, h in METHODS.items()]
    cols.append(Column("MC", "Monte Carlo half-interval %", _pct("mc_interval_pct")))
    write_table_files(df, csv_path, tex_path, html_path, cols, caption["tex"], "tab:stereo-uq-regime-invariance", prov,
                      sources=[inv_path], caption_html=caption["text"])
    log.info("wrote %s (%d rows)", csv_path, len(df))


if "snakemake" in globals():
    main(snakemake.input.invariance, snakemake.output.csv, snakemake.output.tex, snakemake.output.html,
         snakemake.params.caption, snakemake.log[0])
