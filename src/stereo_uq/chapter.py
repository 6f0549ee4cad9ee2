"""The chapter's results as a LaTeX fragment: figures, tables and the key numbers as macros.

Every number in the fragment is computed here from files the pipeline wrote;
nothing is typed by hand. The fragment needs ``graphicx`` and ``booktabs`` and
``\\input``s into a thesis; ``\\SUQReportDir`` (default ``.``) is the folder
that holds ``figures/`` and ``tables/``.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

from .tables import latex_escape

__all__ = ["key_numbers", "results_fragment", "rst_to_text", "METHOD_MACRO"]

METHOD_MACRO = {"linearised": "Lin", "unscented": "UT", "second_order": "SecondOrder", "cubature": "Cubature",
                "gauss_hermite": "GaussHermite", "inverse_depth": "InverseDepth"}
CRITERION_MACRO = {"coverage": "Coverage", "hellinger": "Hellinger", "kl": "KL", "verdict": "Verdict"}


def rst_to_text(rst: str) -> str:
    """Plain caption text from a short reStructuredText caption (joins lines, drops markup)."""
    text = " ".join(line.strip() for line in rst.strip().splitlines())
    return re.sub(r"[*`]", "", text)


def _fmt(v: float) -> str:
    return f"{v:.3g}"


def key_numbers(thresholds: pd.DataFrame, depth_metrics: pd.DataFrame, depth_mc: pd.DataFrame, settings: dict,
                all_metrics: pd.DataFrame | None = None) -> dict:
    """Macro name (letters only) -> text, from the regime thresholds and the depth sweep.

    For each method and criterion: the threshold d/sigma_d, the largest trusted
    depth on the configured rig and its MC interval (or the range limit with
    a "beyond"/"below" wording when the threshold was not crossed). From ``all_metrics`` (every scenario),
    the range of the inverse-depth coverage on the geometries where it is not exactly linear.
    """
    out = {
        "SUQFocalPx": _fmt(settings["focal_px"]), "SUQBaselineM": _fmt(settings["baseline_m"]),
        "SUQSigmaPx": _fmt(settings["sigma_px"]), "SUQSamples": f"{settings['samples']:,}".replace(",", "\\,"),
        "SUQCoverageLevel": _fmt(100 * settings["coverage_level"]),
        "SUQTrustCoverageMin": _fmt(settings["coverage_min"]), "SUQTrustKLMax": _fmt(settings["kl_max"]),
        "SUQTrustHellingerMax": _fmt(settings["hellinger_max"]), "SUQDMinPx": _fmt(settings["d_min_px"]),
        "SUQZMaxM": _fmt(settings["focal_px"] * settings["baseline_m"] / settings["d_min_px"]),
        "SUQMaxRejectedFraction": _fmt(depth_mc["rejected_fraction"].max()),
        "SUQUnstablePoints": str(int(depth_mc["moments_unstable"].sum())),
    }
    for r in thresholds.itertuples():
        base = f"SUQ{METHOD_MACRO.get(r.method, r.method.title())}{CRITERION_MACRO[r.criterion]}"
        out[base + "Dsd"] = _fmt(r.threshold)
        if r.status.startswith("crossed"):
            out[base + "DepthM"] = _fmt(r.depth_m)
            out[base + "DepthRangeM"] = f"{_fmt(r.depth_high_m)}--{_fmt(r.depth_low_m)}"
            out[base + "Phrase"] = f"up to {_fmt(r.depth_m)}~m ($d/\\sigma_d \\geq {_fmt(r.threshold)}$)"
        elif r.status == "trusted over the whole range":
            out[base + "DepthM"] = f"beyond {_fmt(r.depth_m)}"
            out[base + "DepthRangeM"] = f"beyond {_fmt(r.depth_m)}"
            out[base + "Phrase"] = (f"over the whole swept range, to {_fmt(r.depth_m)}~m "
                                    f"($d/\\sigma_d = {_fmt(r.threshold)}$)")
        else:
            out[base + "DepthM"] = f"below {_fmt(r.depth_m)}"
            out[base + "DepthRangeM"] = f"below {_fmt(r.depth_m)}"
            out[base + "Phrase"] = f"nowhere in the swept range (not even at {_fmt(r.depth_m)}~m)"
    if all_metrics is not None:
        inv = all_metrics[(all_metrics["method"] == "inverse_depth") & (all_metrics["geometry"] != "rectified")]
        if len(inv):
            out["SUQInverseDepthOtherGeometries"] = ", ".join(sorted(set(inv["geometry"]))).replace("_", " ")
            out["SUQInverseDepthOtherCoverageMin"] = _fmt(inv["coverage"].min())
            out["SUQInverseDepthOtherCoverageMax"] = _fmt(inv["coverage"].max())
    # Sibley et al. (2005): MC depth bias over Z sigma_d^2 / d^2 where the expansion holds (d/sigma_d > 10)
    lin = depth_metrics[(depth_metrics["method"] == depth_metrics["method"].iloc[0]) & (depth_metrics["d_over_sigma_d"] > 10)]
    floor = depth_metrics.drop_duplicates(["scenario", "point_id"])
    far = floor[floor["d_over_sigma_d"] == floor["d_over_sigma_d"].min()].iloc[0]
    out["SUQFloorHellingerFar"] = _fmt(far["hellinger_exact_mc_gaussian"])
    out["SUQFarDsd"] = _fmt(far["d_over_sigma_d"])
    out["SUQFarDepthM"] = _fmt(far["z_true_m"])
    if len(lin):
        pred = lin["z_true_m"] / lin["d_over_sigma_d"] ** 2
        ratio = (lin["mc_mean_z_m"] - lin["z_true_m"]) / pred
        w = 1 / (lin["mc_mean_z_se_m"] / pred) ** 2
        out["SUQSibleyRatio"] = _fmt(float(np.sum(w * ratio) / np.sum(w)))
        out["SUQSibleyRatioSE"] = _fmt(float(1 / np.sqrt(np.sum(w))))
    return out


def results_fragment(macros: dict, figures: list[tuple[str, str]], tables: list[str], summary: str) -> str:
    """The LaTeX fragment: macros, a summary paragraph, figures with captions, and ``\\input`` tables."""
    lines = [
        "% Generated by the stereo-uq pipeline (rule chapter_results); do not edit by hand.",
        "% Needs \\usepackage{graphicx} and \\usepackage{booktabs}.",
        "\\providecommand{\\SUQReportDir}{.}",
    ]
    for k, v in macros.items():
        if not re.fullmatch(r"[A-Za-z]+", k):
            raise ValueError(f"macro name {k!r} must be letters only")
        lines.append(f"\\providecommand{{\\{k}}}{{{v}}}")
    lines += ["", summary, ""]
    for name, caption in figures:
        lines += [
            "\\begin{figure}[htbp]", "  \\centering",
            f"  \\includegraphics[width=\\linewidth]{{\\SUQReportDir/figures/{name}.pdf}}",
            f"  \\caption{{{latex_escape(caption)}}}", f"  \\label{{fig:suq-{name.replace('_', '-')}}}", "\\end{figure}", "",
        ]
    for name in tables:
        lines += [f"\\input{{\\SUQReportDir/tables/{name}.tex}}", ""]
    return "\n".join(lines) + "\n"
