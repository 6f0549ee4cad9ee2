"""The trust criteria against d / sigma_d, measured once, shipped with the library, and looked up.

Layer: pipeline. For a rectified rig the chapter's two trust criteria (the coverage of a method's
ellipsoid and the Hellinger distance between the exact distribution and the method's Gaussian) depend on
the rig, the point and the pixel noise through ``d / sigma_d``, the uL-uR correlation ``corr_u`` and the
noise model, which the shipped table is keyed by; every other quantity is exactly irrelevant or bounded,
and the table ``regime_invariance`` (:func:`invariance_table`) measures each one's effect against the
Monte Carlo floor. Write ``x = (uL, vL, uR, vR)``, ``v_bar = (vL + vR) / 2``, ``d = uL - uR`` and
``u' = uL - d / 2``; then ``(X, Y, Z) = ((u' - cx) b / d + b / 2, (v_bar - cy) b / d, f b / d)``.

- **Lateral and vertical offsets.** Moving the point so that its mean pixels shift by ``a`` in ``uL``
  and ``uR`` (``c`` in ``v``) at the same ``d`` maps every output to ``(X + (a / f) Z, Y + (c / f) Z, Z)``:
  a linear shear ``y -> A y`` of the output, the same for every sample. The input covariance is
  unchanged, so every propagator's sigma points (or Jacobian) move with the mean and each method's
  Gaussian is mapped by the same ``A`` (``UT(A f) = A UT(f)``: the methods are linear in ``f``). The
  ellipsoid membership ``(y - m)^T C^-1 (y - m)`` and the Hellinger distance are invariant under a common
  invertible affine map of both distributions. Hence coverage and Hellinger are the same (tested to
  rounding).
- **The baseline and the focal length at fixed d.** ``b -> s b`` scales the output (``A = s I``); ``f``
  enters only through ``d`` and the shear above.
- **The vL-vR correlation and anisotropic noise (sigma_v != sigma_u).** With the v noise independent of
  the u noise, ``f`` depends on the v noise only through ``v_bar``, and linearly given ``d``:
  ``Y = (mu_v - cy) b / d + (v_bar - mu_v) b / d``. Changing ``var(v_bar)`` by ``s^2`` (through
  ``sigma_v`` or ``corr_v``) therefore maps the exact output by ``Y -> s Y + (1 - s) ((mu_v - cy) / f) Z``,
  a linear map the same for every sample (exactly so sample by sample when only ``sigma_v`` changes).
  The methods map the same way: linearisation and second order depend on the input covariance only
  through ``J Sigma J^T`` and ``tr(H Sigma H Sigma)``, in which only ``var(v_bar)`` appears; the Cholesky
  factor of the interleaved, u-v independent covariance is u-v block diagonal, so a sigma point (or a
  Gauss-Hermite node's v part) moves ``v_bar`` alone at the mean ``d``, where ``f`` is linear in it,
  and contributes ``f(mu)`` to the mean and ``var(v_bar) (b / d)^2`` to ``C_YY`` only. Both criteria are
  unchanged (tested: to rounding for ``sigma_v``, within Monte Carlo error for ``corr_v``).
- **The uL-uR correlation.** ``u'`` is independent of ``d`` for any ``corr_u``
  (``cov(uL - d / 2, d) = 0`` with equal variances), and ``X - b / 2`` is linear in ``u'`` given ``d``: at
  fixed ``d / sigma_d``, ``corr_u`` changes only ``var(u')``, an output map as above, for the truth,
  linearisation, second order and the inverse-depth Gaussian. The sigma-point methods (UT, cubature,
  Gauss-Hermite) are not invariant: the Cholesky columns of the u block move ``d`` by
  ``sigma_d sqrt((1 -+ corr_u) / 2)``, unequal steps in the non-linear direction. So ``corr_u`` is a key
  of the table, measured on a grid at the curve rig's ``sigma_d`` (so that ``d_min / sigma_d`` stays the
  same), and looked up by linear interpolation in ``corr_u`` between grid values.
- **The estimand's d_min / sigma_d.** The methods ignore it; it removes the mass
  ``eps = Phi(d_min / sigma_d - d / sigma_d)`` of the truth, which moves a coverage by at most
  ``eps / (1 - eps)`` and a Hellinger distance by at most ``sqrt(1 - sqrt(1 - eps))``; the lookup
  accepts ``d_min / sigma_d <= 1`` and the invariance table measures the thresholds' shift there.
- **The noise model.** Each elliptical model configured (``regime_curves.noise_models``) has curves of
  its own (``d / sigma_d`` by the model's scale), keyed by :attr:`stereo_uq.geometry.noise.NoiseModel.key`.
- **Calibration uncertainty.** With rig-parameter sigmas every method propagates the augmented input (the
  pixels and the ``k`` parameters drawn, ``n = 4 + k``) and the exact distribution is the ensemble's mixture
  over rigs (:mod:`stereo_uq.groundtruth.ensemble`). The yaw is a disparity offset ``f psi (1 + a^2)``
  (:mod:`stereo_uq.propagation.calibrated`; ``a`` the right pixel's normalised column, ~0 on axis), so it enters
  as the ratio ``f sigma_psi / sigma_d``, the key ``yaw_ratio`` of the calibrated curves (Gaussian noise,
  ``corr_u = 0``; linear interpolation between the tabulated ratios). On the axis the focal length and the baseline
  scale the depth by ``(1 + delta_f / f)(1 + delta_b / b)`` (the baseline X and Y too, near 0 there), so they enter
  as the scale ratio ``sqrt((sigma_f / f)^2 + (sigma_b / b)^2)``, the key ``scale_ratio``; the sets draw the focal
  length, and again the baseline (``baseline_share`` 1: not the same beyond the Monte Carlo floor, the point's
  direction moves with f only), and a ratio of both is looked up in both, the more cautious answer
  (:data:`~stereo_uq.trust.curve_keys.SHARE_PURE`). Off the axis the focal length's error moves Z but
  not X, a lateral error ``|a| sigma_f`` that pixel noise alone does not see: the focal length's scale sets are
  measured off the axis too (``axis_offset``; the baseline's error is along the ray, the same off it), and points
  where that error exceeds :data:`LATERAL_ON_AXIS` of the pixels' lateral sigma take the more cautious of both
  (:func:`cautious_thresholds`). The principal point's cx moves X alone at the nominal depth, which the unscented
  transform's and cubature's points see: beyond its bound (:data:`CALIBRATION_BOUNDS`) the lookup also reads twin
  sets that draw it (``cx_ratio``) and takes the more cautious answer; cy and the pitch are row errors, inert for
  every method. The sigma-point
  methods depend on ``n`` itself: their points sit ``sqrt(n)`` standard deviations out, so the UT's and
  cubature's Hellinger distances grow with ``n`` at a fixed yaw, and Gauss-Hermite's ``5**n`` nodes exceed the
  propagator's cap from ``n = 8`` (undefined there). So ``n`` is a key too, each made up by inert parameters
  (:func:`stereo_uq.trust.curve_measure.inert_added`). The other parameters enter within
  :data:`CALIBRATION_BOUNDS` (the reasons are there), which the invariance table measures at the bounds;
  beyond them, above the largest yaw or scale ratio or at ``corr_u != 0``, :func:`calibrated_key` says why and a
  quick calibrated sweep answers instead. Correlated parameters are looked up in independent brackets
  (:mod:`stereo_uq.trust.curve_corr`: the depth is an affine map of an independent calibration's to first order).

So a few curves per method and criterion answer every rectified rig: the shipped table
``data/regime_curves.parquet`` (made by the rules ``regime_curves_part`` and ``regime_curves`` and copied
there by the rule ``ship_regime_curves``; its provenance is in the file's metadata), from which
:func:`lookup_thresholds` gives, for any limits and any of the tabulated ellipsoid levels, the
threshold ``k`` of each method: the method is trusted while ``Z <= f b / (k sigma_d)``.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pandas as pd

from stereo_uq.core.sourcehash import module_sha256
from stereo_uq.evaluation.thresholds import TRUST_CRITERIA, level_column, trust_thresholds
from stereo_uq.pipeline import store as io
from stereo_uq.trust.curve_keys import (CALIBRATED_COVERAGE_MAX, CALIBRATION_BOUNDS, SCALE_INERT, CalibratedKey,
                                        LATERAL_ON_AXIS, axis_view, calibrated_key, calibrated_scales, kind_view,
                                        calibration_ratios, lateral_off_axis, lateral_ratio)
from stereo_uq.trust.curve_interp import calibrated_rows, curves_at
from stereo_uq.trust.curve_memo import _memo, own_table
from stereo_uq.trust.curve_measure import CURVE_RIG  # the rig the curves are measured on
from stereo_uq.trust.curve_widen import cautious_thresholds, widen_for_interpolation

__all__ = ["shipped_curves", "shipped_frame", "shipped_provenance",
           "lookup_thresholds", "widen_for_interpolation", "SHIPPED", "curve_rig",
           "curves_at",
           "corr_u_range",
           "shipped_settings_match", "MEASURING_MODULE", "measuring_code_sha256", "curves_code_note",
           "CURVE_SETTINGS_IGNORED", "CALIBRATION_BOUNDS", "CALIBRATED_COVERAGE_MAX", "calibration_ratios", "calibrated_key",
           "CalibratedKey", "calibrated_scales", "SCALE_INERT", "axis_view", "cautious_thresholds", "LATERAL_ON_AXIS",
           "lateral_ratio", "lateral_off_axis", "kind_view"]

#: Keys of the config's ``regime_curves`` that do not change the curves themselves.
CURVE_SETTINGS_IGNORED = ("reuse_shipped",)

#: The shipped table.
SHIPPED = Path(__file__).resolve().parent / "data" / "regime_curves.parquet"




def curve_rig() -> dict:
    return dict(CURVE_RIG)


def shipped_curves() -> tuple[pd.DataFrame, dict]:
    """The curves shipped with the library and their provenance (read once per process; a copy each call).

    Returns
    -------
    curves : pandas.DataFrame
        Per method, noise model, correlation and level: each criterion against ``d / sigma_d``
        (dimensionless), with standard errors.
    provenance : dict
        The config hash, settings and code hash that measured them."""
    df, prov = _read_shipped()
    return df.copy(), dict(prov)


def shipped_provenance() -> dict:
    """The shipped curves' provenance alone (a copy), without copying the table."""
    return dict(_read_shipped()[1])


def shipped_frame() -> pd.DataFrame:
    """The shipped curves themselves, not a copy: for the lookups of this package, which only read them and memoise
    what they derive from them (do not modify it: a caller that may takes :func:`shipped_curves`)."""
    return _read_shipped()[0]


@functools.lru_cache(maxsize=1)
def _read_shipped():
    df, prov = io.read_table(SHIPPED, "regime_curves")
    # the lookups filter these rows dozens of times a call: NumPy object columns take rows far faster than Arrow ones
    for c in ("method", "variant", "noise_model"):
        df[c] = df[c].astype(object)
    return own_table(df), prov


#: The module whose code measures the curves (:func:`~stereo_uq.trust.curve_measure.measure_curves`), package-relative.
MEASURING_MODULE = "trust/curve_measure.py"


def measuring_code_sha256(root: Path | None = None) -> str:
    """SHA-256 of the library code that measures the curves: :data:`MEASURING_MODULE` and its import closure
    (:func:`stereo_uq.core.sourcehash.module_sha256`); rule ``ship_regime_curves`` records it in the shipped file.

    Parameters
    ----------
    root : path, optional
        The ``stereo_uq`` package folder (default: the one imported).

    Returns
    -------
    str
        The hex digest.
    """
    return module_sha256(MEASURING_MODULE, root)


def curves_code_note(provenance: dict | None = None) -> str:
    """Why the shipped curves may be stale: ``""`` where the code that measured them is the code installed, else
    a sentence saying so and what to do (``advise`` prints it as a warning).

    Parameters
    ----------
    provenance : dict, optional
        The curves' provenance (default: the shipped file's).

    Returns
    -------
    str
    """
    prov = shipped_provenance() if provenance is None else provenance
    have, now = prov.get("measuring_code_sha256"), measuring_code_sha256()
    if have == now:
        return ""
    what = ("carry no hash of the code that measured them" if not have else
            f"were measured by other library code (hash {have[:12]}; the code installed: {now[:12]})")
    return (f"the shipped curves {what}: their thresholds may be stale. `advise --verify` checks the boundary on "
            "your rig with a fresh Monte Carlo run; the workflow's rule ship_regime_curves, with "
            "regime_curves.reuse_shipped: false on the full config, re-measures and re-ships them (hours)")


def shipped_settings_match(curves: dict, seed: int, d_min_px: float) -> bool:
    """Whether the shipped curves were computed with exactly these settings (the config's ``regime_curves``
    with its defaults, the seed and the estimand): then the workflow reuses them instead of recomputing the
    same numbers (the curves are a deterministic function of the settings)."""
    import json

    want = {k: v for k, v in dict(curves, seed=seed, d_min_px=d_min_px).items() if k not in CURVE_SETTINGS_IGNORED}
    try:
        have = _read_shipped()[1].get("curves", {})
    except io.CorruptTableError:  # written by another version of the schema: recompute, then ship anew
        return False
    have = {k: v for k, v in have.items() if k not in CURVE_SETTINGS_IGNORED}
    norm = lambda d: json.dumps(json.loads(json.dumps(d, default=float)), sort_keys=True)  # noqa: E731
    return norm(want) == norm(have)


def corr_u_range(curves: pd.DataFrame, noise_model: str = "gaussian") -> tuple[float, float]:
    """The ``corr_u`` range the curves of ``noise_model`` are tabulated over (memoised on the package's own tables)."""
    return _memo(_corr_u_range, curves, noise_model)


def _corr_u_range(curves: pd.DataFrame, noise_model: str) -> tuple[float, float]:
    c = curves.loc[curves["noise_model"] == noise_model, "corr_u"]
    return (float(c.min()), float(c.max())) if len(c) else (np.nan, np.nan)


def lookup_thresholds(curves: pd.DataFrame, coverage_min: float, hellinger_max: float,
                      level: float = 0.95, corr_u: float = 0.0, noise_model: str = "gaussian", yaw_ratio: float = 0.0,
                      input_dim: int = 4, scale_ratio: float = 0.0, widen: bool = True,
                      off_axis: bool = False) -> pd.DataFrame:
    """Per method, the threshold ``k`` in ``d / sigma_d`` of each trust criterion and the verdict, with
    intervals (:func:`stereo_uq.evaluation.thresholds.trust_thresholds` on the curves of ``noise_model`` at ``corr_u``,
    or the calibrated ones at ``yaw_ratio``, ``scale_ratio`` and ``input_dim``, :func:`curves_at`, for these limits; a
    calibrated verdict's interval holds the interpolation in the yaw and scale ratios,
    :func:`widen_for_interpolation`, unless ``widen`` is False; ``off_axis``: :func:`axis_view`)."""
    if input_dim > 4:  # the rows a calibrated lookup can read: its n, and the pixel-only ones the inert n stand in for
        curves = _memo(calibrated_rows, curves, int(input_dim), noise_model)
    every = curves
    curves = curves_at(curves, corr_u, noise_model, yaw_ratio, input_dim, scale_ratio, off_axis)
    col = level_column(level)
    if col not in curves.columns:
        have = sorted(float(c.split("_")[1]) / 1000 for c in curves.columns if c.startswith("coverage_")
                      and not c.endswith("_se"))
        raise ValueError(f"the shipped curves hold coverage at levels {have}, not {level}")
    if not 0 < coverage_min < 1:
        raise ValueError(f"coverage_min must lie in (0, 1), got {coverage_min}")
    if not 0 < hellinger_max < 1:
        raise ValueError(f"hellinger_max must lie in (0, 1), got {hellinger_max}")
    m = curves.assign(coverage=curves[col], coverage_se=curves[level_column(level, True)])
    thr = trust_thresholds(m, {"coverage": coverage_min, "hellinger": hellinger_max}, criteria=TRUST_CRITERIA)
    if input_dim > 4 and widen:  # the interpolation in the yaw and scale ratios is in a calibrated interval too
        thr = widen_for_interpolation(thr, every, coverage_min, hellinger_max, level, yaw_ratio, input_dim,
                                      scale_ratio, off_axis)
    return thr
