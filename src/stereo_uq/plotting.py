"""Shared figure conventions: one style file, one colour and label per method, PDF + PNG output."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .io import atomic_path  # noqa: E402

__all__ = ["STYLE", "METHOD_COLOURS", "METHOD_LABELS", "MC_COLOUR", "use_style", "save_figure",
           "method_colour", "method_label", "ellipse_points"]

STYLE = Path(__file__).with_name("stereo_uq.mplstyle")
MC_COLOUR = "0.25"
METHOD_COLOURS = {
    "linearised": "#d95f02",
    "unscented": "#1b9e77",
    "second_order": "#7570b3",
    "cubature": "#e7298a",
    "gauss_hermite": "#66a61e",
}
METHOD_LABELS = {
    "linearised": "Linearisation (EKF)",
    "unscented": "Unscented (UKF)",
    "second_order": "Second-order Taylor",
    "cubature": "Cubature (CKF)",
    "gauss_hermite": "Gauss-Hermite",
}


def use_style():
    plt.style.use(STYLE)


def method_colour(method: str) -> str:
    return METHOD_COLOURS.get(method, "0.5")


def method_label(method: str, variant: str = "default") -> str:
    base = METHOD_LABELS.get(method, method)
    return base if variant in ("default", "", None) else f"{base} [{variant}]"


def save_figure(fig, pdf_path, png_path=None):
    """Save ``fig`` as vector PDF and PNG (atomically), then close it."""
    png_path = png_path or str(Path(pdf_path).with_suffix(".png"))
    for path, fmt in ((pdf_path, "pdf"), (png_path, "png")):
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=fmt)
    plt.close(fig)


def ellipse_points(mean2, cov2, r2: float, n: int = 200) -> np.ndarray:
    """Boundary ``(n, 2)`` of ``{x: (x - m)^T C^-1 (x - m) = r2}`` for a 2-D mean and covariance."""
    w, V = np.linalg.eigh(np.asarray(cov2, dtype=float))
    t = np.linspace(0, 2 * np.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)], axis=1)
    return np.asarray(mean2) + (circle * np.sqrt(r2 * np.clip(w, 0, None))) @ V.T
