"""Chapter tables: built from config and metrics, written as CSV and booktabs LaTeX.

Every table file states the config hash and the source files that produced
it (a ``#`` comment line in CSV, a ``%`` comment in LaTeX).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from .io import atomic_path, config_hash
from .labels import method_label

__all__ = ["setup_table", "accuracy_summary", "runtime_table", "write_table_files", "DEPTH_BANDS", "latex_escape",
           "machine_description"]


def machine_description() -> str:
    """CPU model, core count and Python version of this machine."""
    import os
    import platform

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next((l.split(":", 1)[1].strip() for l in fh if l.startswith("model name")), cpu)
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"

#: d / sigma_d bands of the accuracy summary (upper bound inclusive).
DEPTH_BANDS = ((50.0, np.inf), (20.0, 50.0), (8.0, 20.0), (5.0, 8.0), (0.0, 5.0))


_LATEX = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "_": r"\_", "#": r"\#", "$": r"\$", "{": r"\{",
          "}": r"\}", "^": r"\^{}", "~": r"\textasciitilde{}", "σ": r"$\sigma$", "±": r"$\pm$", "≤": r"$\leq$",
          "≥": r"$\geq$", "<": r"$<$", ">": r"$>$", "|": r"\textbar{}"}


def latex_escape(s: str) -> str:
    """Escape LaTeX specials and typeset the few non-ASCII symbols used in labels ("σd" -> sigma_d)."""
    return "".join(_LATEX.get(ch, ch) for ch in s.replace("σd", "\0")).replace("\0", r"$\sigma_d$")


def setup_table(config: dict) -> pd.DataFrame:
    """Every assumed setting with its value, unit and reason (all are assumptions: the chapter's
    experiment sections are not available)."""
    r, n, d, m = config["rig"], config["noise"], config["defaults"], config["montecarlo"]
    ut = config["methods"]["unscented"]
    rows = [
        ("rig", "focal length", r["focal_px"], "px", "KITTI-like rectified rig (Geiger et al. 2012, seq. 00)"),
        ("rig", "baseline", r["baseline_m"], "m", "KITTI-like rectified rig"),
        ("rig", "principal point cx", r["cx"], "px", "KITTI-like rectified rig"),
        ("rig", "principal point cy", r["cy"], "px", "KITTI-like rectified rig"),
        ("rig", "image size", f"{r['image_width_px']} x {r['image_height_px']}", "px", "KITTI image size; points must project inside"),
        ("rig", "lens distortion (k1,k2,p1,p2,k3)", ", ".join(f"{v:g}" for v in r["distortion"]), "-",
         "used only by the distorted and verged geometries (KITTI raw camera 00 lens); rectified images are distortion-free"),
        ("rig", "vergence (total toe-in)", r["vergence_deg"], "deg", "used only by the verged geometries"),
        ("noise", "pixel noise std", n["sigma_px"], "px", "typical sub-pixel matcher error; image noise only (chapter footnote 1)"),
        ("noise", "uL-uR correlation", n["corr_u"], "-", "independent matching errors"),
        ("noise", "vL-vR correlation", n["corr_v"], "-", "independent matching errors"),
        ("point", "default depth", d["depth_m"], "m", "mid-range of a driving scene"),
        ("point", "default lateral X", d["lateral_m"], "m", "slightly off the optical axis"),
        ("point", "default height Y", d["height_m"], "m", "slightly below the optical axis"),
        ("estimand", "smallest valid disparity d_min", config["estimand"]["d_min_px"], "px",
         "no moment of Z exists for Gaussian disparity (its density at d = 0 is positive), so every moment is of the "
         "point conditioned on d > d_min, a matcher's valid range; a quarter pixel keeps Z below "
         f"f b / d_min = {r['focal_px'] * r['baseline_m'] / config['estimand']['d_min_px']:.4g} m (about ten times "
         "the deepest point swept), removes a small counted fraction of samples (rejected_fraction per point) and "
         "bounds every moment so that the Monte Carlo standard errors are honest at the trust boundary"),
        ("estimand", "d_min values of the sensitivity table", ", ".join(f"{v:g}" for v in config["estimand"]["sensitivity_d_min_px"]),
         "px", "how far the thresholds move with the estimand"),
        ("Monte Carlo", "samples per point", m["samples"], "-", "MC standard error well below the effects measured"),
        ("Monte Carlo", "block size", m["block_size"], "samples", "seeding unit; bounds memory"),
        ("Monte Carlo", "shards per scenario", m["shards"], "-", "parallelism only; results do not depend on it"),
        ("Monte Carlo", "jackknife groups", m["groups"], "-", "MC uncertainty of every metric"),
        ("Monte Carlo", "estimator", m["estimator"], "-",
         "control_variate: antithetic pairs and the second-order Taylor polynomial as a control variate; at the same "
         "samples its variance of the depth variance is 10-8000 times lower for d/sigma_d >= 8 at about 1.3 times the "
         "CPU time (benchmarks/README.md), so the same run has a far lower noise floor; each point falls back to plain "
         "where that is more precise (near the trust boundary), and non-rectified geometries use plain"),
        ("UT", "alpha", ut["alpha"], "-", "Julier (2002) scaled UT; alpha = 1 keeps W_m0 = lambda/(n+lambda) = 0"),
        ("UT", "beta", ut["beta"], "-", "optimal for Gaussian priors"),
        ("UT", "kappa", ut["kappa"], "-", "common default (n + kappa = 4)"),
        ("metrics", "coverage level", config["metrics"]["coverage_level"], "-", "95 % ellipsoid"),
        ("metrics", "coverage samples", config["metrics"]["coverage_samples"], "-", "first blocks of the MC run"),
        ("metrics", "trust: min coverage", config["metrics"]["trust_coverage_min"], "-", "chosen threshold"),
        ("metrics", "trust: max Hellinger distance to the exact distribution", config["metrics"]["trust_hellinger_max"],
         "-", "a moment-free divergence that exists at every point; for nearly Gaussian pairs H^2 is about KL / 4, "
         "so 0.1 matches the KL limit below"),
        ("metrics", "reported: max KL(MC || method)", config["metrics"]["trust_kl_max"], "nats",
         "moment criterion on the declared estimand; reported, not used for trust"),
    ]
    for name, sc in config["scenarios"].items():
        v = sc["values"]
        desc = (f"{v['start']:g} to {v['stop']:g}, {v['num']} {v.get('spacing', 'linear')}" if isinstance(v, dict)
                else ", ".join(f"{x:g}" for x in v))
        extra = ", ".join(f"{k} = {x:g}" for k, x in sc.get("set", {}).items())
        if "samples" in sc:
            extra = (extra + ", " if extra else "") + f"{sc['samples']} MC samples per point"
        rows.append((f"scenario {name}", f"sweep of {sc['sweep']}", desc, "-", (extra + "; " if extra else "") + sc.get("geometry", "rectified")))
    return pd.DataFrame(rows, columns=["group", "parameter", "value", "unit", "why (assumption)"]).astype({"value": str})


def _band_label(lo, hi):
    return f"d/σd > {lo:g}" if np.isinf(hi) else f"{lo:g} < d/σd ≤ {hi:g}"


def accuracy_summary(metrics: pd.DataFrame) -> pd.DataFrame:
    """Per method and d/sigma_d band (depth sweeps): mean of each metric over the band's points with its
    MC standard error ``sqrt(sum se^2) / n`` (points have independent MC runs)."""
    rows = []
    for lo, hi in DEPTH_BANDS:
        band = metrics[(metrics["d_over_sigma_d"] > lo) & (metrics["d_over_sigma_d"] <= hi)]
        for (method, variant), g in band.groupby(["method", "variant"], sort=False):
            k = len(g)

            def ms(col, scale=1.0):
                return scale * g[col].mean(), scale * np.sqrt((g[col + "_se"] ** 2).sum()) / k

            e, e_se = ms("rel_mean_err_z", 100.0)
            s, s_se = ms("std_ratio_z")
            kl, kl_se = ms("kl_mc_method_nats")
            h, h_se = ms("hellinger_exact")
            c, c_se = ms("coverage")
            rows.append({
                "band": _band_label(lo, hi),
                "depth_m": f"{g['z_true_m'].min():.3g}-{g['z_true_m'].max():.3g}",
                "points": k, "method": method_label(method, variant),
                "depth_err_pct": e, "depth_err_pct_se": e_se, "std_ratio_z": s, "std_ratio_z_se": s_se,
                "kl_nats": kl, "kl_nats_se": kl_se, "hellinger": h, "hellinger_se": h_se,
                "coverage": c, "coverage_se": c_se,
                "unstable_points": int(g["moments_unstable"].sum()),
            })
    return pd.DataFrame(rows)


def runtime_table(propagated: pd.DataFrame, mc_bench: pd.DataFrame, machine: str) -> pd.DataFrame:
    """Microseconds per point per method (median over the pipeline's propagate jobs) and MC samples
    per second (from the Monte Carlo jobs' benchmark files)."""
    rows = []
    for method, g in propagated.groupby("method", sort=False):
        rows.append({"what": method_label(method), "microseconds_per_point": 1e6 * g["seconds_per_point"].median(),
                     "mc_samples_per_second": np.nan, "machine": machine})
    rate = mc_bench["samples"].sum() / mc_bench["s"].sum()
    rows.append({"what": "Monte Carlo, all shards (per point of its run)",
                 "microseconds_per_point": 1e6 * mc_bench["s"].sum() / mc_bench["points"].sum(),
                 "mc_samples_per_second": rate, "machine": machine})
    return pd.DataFrame(rows)


def _fmt_pm(v, se):
    if not np.isfinite(v):
        return "--"
    return f"{v:.3g} ± {se:.2g}"


def write_table_files(df: pd.DataFrame, csv_path, tex_path, caption: str, label: str, provenance: dict,
                      pm: dict | None = None, sources=(), column_format: str | None = None):
    """Write ``df`` as CSV (full precision) and booktabs LaTeX (via pandas Styler).

    ``pm`` maps a display column name to ``(value_col, se_col)``: in LaTeX the
    two are shown as "value ± se".
    """
    header = f"config_hash={config_hash(provenance)}; sources={','.join(str(s) for s in sources)}"
    with atomic_path(csv_path) as tmp:
        with open(tmp, "w") as fh:
            fh.write(f"# {header}\n")
            df.to_csv(fh, index=False)
    show = df.copy()
    for name, (v, se) in (pm or {}).items():
        show[v] = [_fmt_pm(a, b) for a, b in zip(df[v], df[se])]
        show = show.drop(columns=[se]).rename(columns={v: name})

    show.columns = [latex_escape(str(c)) for c in show.columns]
    show = show.map(lambda x: latex_escape(x) if isinstance(x, str) else x)
    tex = show.style.hide(axis="index").format(precision=4, na_rep="--").to_latex(
        hrules=True, caption=latex_escape(caption), label=label, position="htbp", position_float="centering",
        column_format=column_format)
    if show.shape[1] > 6:  # wide tables are scaled to the text width
        tex = tex.replace("\\begin{tabular}", "\\resizebox{\\linewidth}{!}{%\n\\begin{tabular}", 1)
        tex = tex.replace("\\end{tabular}", "\\end{tabular}}", 1)
    else:
        tex = tex.replace("\\begin{tabular}", "\\small\n\\begin{tabular}", 1)
    with atomic_path(tex_path) as tmp:
        Path(tmp).write_text(f"% {header}\n% provenance: {json.dumps(provenance, sort_keys=True, default=str)[:2000]}\n{tex}")
