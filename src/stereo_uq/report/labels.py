"""Human-readable names of methods and criteria, shared by tables, figures and the chapter text."""

from __future__ import annotations

__all__ = ["METHOD_LABELS", "METHOD_SHORT", "method_label", "short_label", "CRITERION_LABELS"]

METHOD_LABELS = {
    "linearised": "Linearisation (EKF)",
    "unscented": "Unscented (UKF)",
    "second_order": "Second-order Taylor",
    "cubature": "Cubature (CKF)",
    "gauss_hermite": "Gauss-Hermite",
    "inverse_depth": "Inverse depth (linearised)",
}

#: Short labels for figure legends (the captions and tables give the full names).
METHOD_SHORT = {"linearised": "linearised (EKF)", "unscented": "unscented (UKF)", "second_order": "2nd-order Taylor",
                "cubature": "cubature (CKF)", "gauss_hermite": "Gauss-Hermite", "inverse_depth": "inverse depth"}

#: criterion of :data:`stereo_uq.evaluation.thresholds.CRITERIA` (and ``verdict``) -> label
CRITERION_LABELS = {
    "coverage": "coverage",
    "hellinger": "Hellinger (exact)",
    "kl": "KL(MC || method)",
    "verdict": "verdict",
}


def method_label(method: str, variant: str = "default") -> str:
    """The label of a method (and its variant, if not the default)."""
    base = METHOD_LABELS.get(method, method)
    return base if variant in ("default", "", None) else f"{base} [{variant}]"


def short_label(method: str, variant: str = "default") -> str:
    """The figure-legend label of a method."""
    base = METHOD_SHORT.get(method, method)
    return base if variant in ("default", "", None) else f"{base} [{variant}]"
