"""A sparse stereo matcher for rectified pairs: corner features, NCC along the row, sub-pixel peak,
left-right and peak-ratio rejection. Vectorised over features.

Layer: geometry and noise. It stands for "a plain sub-pixel matcher" whose errors the chapter
measures against ground truth (:mod:`stereo_uq.realdata.errors`); it is not meant to be a good matcher.

Algorithm (:func:`match_features`):

1. Features: Harris corners of the left image (:func:`skimage.feature.corner_harris`, local maxima
   at least ``min_distance`` apart, the ``max_features`` strongest), far enough from the border for a
   whole window at every candidate disparity.
2. For each feature ``(x, y)`` and integer disparity ``k`` in ``[d_lo, d_hi]``, the normalised cross
   correlation of the ``window x window`` patch of the left image at ``(x, y)`` with the right
   image's patch at ``(x - k, y)`` (the match of left pixel ``x`` is ``x - d``).
3. Sub-pixel: the vertex of the parabola through the NCC at ``k* - 1, k*, k* + 1``,
   ``delta = (c- - c+) / (2 (c- - 2 c0 + c+))``; disparity ``k* + delta``. (A parabola on NCC pulls
   estimates toward integers: "pixel locking", measured by :mod:`stereo_uq.realdata.errors`.)
4. Rejection, in this order (``reason``): the peak at an end of the range (``edge``); best NCC below
   ``ncc_min`` (``ncc``); the best NCC outside ``k* +- 1`` over the best above ``peak_ratio_max``
   (``ambiguous``); matching the right patch back along the left row lands more than ``lr_max_px``
   from ``x`` (``left-right``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

__all__ = ["MatcherSettings", "detect_features", "match_features", "ncc_profiles", "REASONS", "MATCHER_KEYS"]

#: The config keys of ``realdata`` that are :class:`MatcherSettings` fields.
MATCHER_KEYS = ("window_px", "max_features", "min_distance_px", "ncc_min", "peak_ratio_max", "lr_max_px")

REASONS = ("", "edge", "ncc", "ambiguous", "left-right")


@dataclass(frozen=True)
class MatcherSettings:
    """The matcher's settings (config ``realdata``: ``window_px``, ``max_features``, ``min_distance_px``,
    ``ncc_min``, ``peak_ratio_max``, ``lr_max_px``)."""

    window_px: int = 11
    max_features: int = 1500
    min_distance_px: int = 4
    ncc_min: float = 0.8
    peak_ratio_max: float = 0.9
    lr_max_px: float = 1.0

    def __post_init__(self):
        if self.window_px < 3 or self.window_px % 2 == 0:
            raise ValueError(f"realdata.window_px must be an odd integer >= 3, got {self.window_px}")
        if self.max_features < 1:
            raise ValueError(f"realdata.max_features must be >= 1, got {self.max_features}")
        if not -1 < self.ncc_min < 1:
            raise ValueError(f"realdata.ncc_min must lie in (-1, 1), got {self.ncc_min}")
        if not 0 < self.peak_ratio_max <= 1:
            raise ValueError(f"realdata.peak_ratio_max must lie in (0, 1], got {self.peak_ratio_max}")
        if self.lr_max_px < 0:
            raise ValueError(f"realdata.lr_max_px must be >= 0, got {self.lr_max_px}")

    @classmethod
    def from_config(cls, realdata: dict) -> MatcherSettings:
        """The settings of the config's ``realdata`` section (its keys of :data:`MATCHER_KEYS`)."""
        return cls(**{k: realdata[k] for k in MATCHER_KEYS})


def detect_features(img: np.ndarray, settings: MatcherSettings, border: tuple[int, int, int, int],
                    mask: np.ndarray | None = None) -> np.ndarray:
    """Harris corners ``(F, 2)`` as integer ``(x, y)``, strongest first, inside
    ``border = (left, right, top, bottom)`` margins and where ``mask`` (``(H, W)`` bool) is True."""
    from skimage.feature import corner_harris, corner_peaks

    H, W = img.shape
    response = corner_harris(img / 255.0, sigma=1.0)
    allowed = np.zeros((H, W), bool)
    left, right, top, bottom = border
    allowed[top:H - bottom, left:W - right] = True
    if mask is not None:
        allowed &= mask
    response = np.where(allowed, response, 0.0)
    peaks = corner_peaks(response, min_distance=settings.min_distance_px, threshold_rel=1e-3, exclude_border=False)
    if not len(peaks):
        return np.zeros((0, 2), np.int64)
    strength = response[peaks[:, 0], peaks[:, 1]]
    order = np.argsort(-strength, kind="stable")[: settings.max_features]
    return peaks[order][:, ::-1].astype(np.int64)


def _patches(img, xs, ys, h):
    """``(F, w, w)`` patches centred at integer ``(xs, ys)``."""
    win = sliding_window_view(img, (2 * h + 1, 2 * h + 1))
    return win[ys - h, xs - h]


def _normalised(p):
    """Zero-mean patches over their norm, and whether the norm is positive (texture)."""
    z = p - p.mean(axis=(-2, -1), keepdims=True)
    n = np.sqrt((z * z).sum(axis=(-2, -1), keepdims=True))
    return z / np.where(n > 0, n, 1.0), n[..., 0, 0] > 1e-9


def ncc_profiles(ref: np.ndarray, other: np.ndarray, xs, ys, ks, h: int, sign: int = -1) -> np.ndarray:
    """NCC ``(F, K)`` of ``ref``'s patches at ``(xs, ys)`` with ``other``'s at ``(xs + sign k, ys)`` for each
    integer ``k`` of ``ks`` (``sign = -1``: left to right, ``+1``: right to left). Untextured: NaN."""
    xs, ys, ks = np.asarray(xs), np.asarray(ys), np.asarray(ks)
    lz, ok = _normalised(_patches(ref, xs, ys, h))
    w = 2 * h + 1
    out = np.empty((xs.size, ks.size))
    strips_x = xs[:, None] + sign * ks[None, :]  # (F, K) centres in `other`
    rows = sliding_window_view(other, (w, w))  # (H - w + 1, W - w + 1, w, w)
    for a in range(0, xs.size, 256):  # 256 features at a time: (256, K, w, w) in memory
        sl = slice(a, a + 256)
        rp = rows[ys[sl, None] - h, strips_x[sl] - h]  # (f, K, w, w)
        rz, rok = _normalised(rp)
        out[sl] = np.einsum("fij,fkij->fk", lz[sl], rz)
        out[sl][~rok] = np.nan
    out[~ok] = np.nan
    return out


def match_features(left: np.ndarray, right: np.ndarray, points: np.ndarray, d_lo: int, d_hi: int,
                   settings: MatcherSettings) -> dict:
    """Match left features ``points`` ``(F, 2)`` (integer ``x, y``) along their rows.

    Parameters
    ----------
    left, right : (H, W) float
    points : (F, 2) int
        Far enough from the border: ``x - d_hi - h >= 0`` and the window inside the image.
    d_lo, d_hi : int
        Integer disparity search range (``d_lo < d_hi``).

    Returns
    -------
    dict of (F,) arrays: ``disparity_px`` (sub-pixel; NaN where rejected), ``ncc`` (best),
    ``peak_ratio``, ``lr_disparity_px`` (integer disparity of the left-right check), ``reason``
    (one of :data:`REASONS`, ``""`` for an accepted match), ``accepted``.
    """
    h = settings.window_px // 2
    xs, ys = points[:, 0].astype(np.int64), points[:, 1].astype(np.int64)
    F = xs.size
    if d_hi - d_lo < 3:
        raise ValueError(f"disparity search range [{d_lo}, {d_hi}] is too short for a sub-pixel peak")
    H, W = left.shape
    if F and (xs.min() - d_hi - h < 0 or xs.max() + h >= W or ys.min() - h < 0 or ys.max() + h >= H):
        raise ValueError("features too close to the border for the window and the disparity range")
    ks = np.arange(d_lo, d_hi + 1)
    c = ncc_profiles(left, right, xs, ys, ks, h, sign=-1)
    c_filled = np.where(np.isfinite(c), c, -np.inf)
    best = np.argmax(c_filled, axis=1)
    rows = np.arange(F)
    c0 = c_filled[rows, best]
    reason = np.full(F, "", dtype=object)
    edge = (best == 0) | (best == ks.size - 1) | ~np.isfinite(c0)
    inner = np.clip(best, 1, ks.size - 2)
    finite = lambda a: np.where(np.isfinite(a), a, 0.0)  # noqa: E731  (rejected as "edge" or "ncc" anyway)
    cm, c_mid, cp = (finite(c_filled[rows, inner + k]) for k in (-1, 0, 1))
    denom = cm - 2 * c_mid + cp
    delta = np.where(denom < 0, (cm - cp) / (2 * np.where(denom < 0, denom, -1.0)), 0.0)
    disp = ks[inner] + np.clip(delta, -0.5, 0.5)
    # the second peak: the best NCC outside best +- 1
    j = np.arange(ks.size)[None, :]
    second = np.where(np.abs(j - best[:, None]) > 1, c_filled, -np.inf).max(axis=1)
    ratio = np.where(c0 > 0, np.maximum(second, 0) / np.where(c0 > 0, c0, 1.0), np.inf)
    # left-right: the right patch at x - k* matched back along the left row
    xr = xs - ks[best]
    ok_lr = (xr + d_hi + h < W) & (xr - h >= 0)
    lr = np.full(F, np.nan)
    if ok_lr.any():
        back = ncc_profiles(right, left, xr[ok_lr], ys[ok_lr], ks, h, sign=+1)
        back = np.where(np.isfinite(back), back, -np.inf)
        lr[ok_lr] = ks[np.argmax(back, axis=1)]
    reason[edge] = "edge"
    reason[(reason == "") & (c0 < settings.ncc_min)] = "ncc"
    reason[(reason == "") & (ratio > settings.peak_ratio_max)] = "ambiguous"
    reason[(reason == "") & ~(np.abs(lr - ks[best]) <= settings.lr_max_px)] = "left-right"
    accepted = reason == ""
    return {"disparity_px": np.where(accepted, disp, np.nan), "ncc": np.where(np.isfinite(c0), c0, np.nan),
            "peak_ratio": ratio, "lr_disparity_px": lr, "reason": reason.astype(str), "accepted": accepted}
