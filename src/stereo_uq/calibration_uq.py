"""Calibration uncertainty beside pixel noise: the triangulated point as a function of the pixels and the
rig's parameters, and the share of the depth variance each parameter causes (linearised).

Layer: propagation. The parameters ``theta = (delta_f [px], delta_b [m], delta_cx [px], delta_cy [px],
psi [rad], phi [rad])`` perturb a rectified rig: the true focal length is ``f + delta_f`` and so on;
``psi`` is a yaw of the right camera (about its y axis) and ``phi`` a pitch (about its x axis) left in
the images after rectification. A measured right pixel ``uR`` is a ray of the true right camera; in the
ideal rectified frame it is

    uR* = cx' + f' tan(atan((uR - cx') / f') - psi),    vR* = cy' + f' tan(atan((vR - cy') / f') - phi)

(primes: the true parameters), and the point is the rectified triangulation of ``(uL, vL, uR*, vR*)``
with ``f', b', cx', cy'``: ``y = g(x, theta)``. What follows from it:

- yaw is a disparity offset ``f tan(psi)`` at the image centre, growing as ``f (1 + a^2) psi`` with the
  normalised image coordinate ``a = (uR - cx) / f`` away from it: it moves Z like disparity noise,
  ``var(Z) = (Z^2 / (f b))^2 (sigma_d^2 + sigma_delta^2)``, ``sigma_delta = f sigma_psi``;
- pitch moves ``vR`` by about ``f phi``, so the row ``v_bar`` by half of it: it changes Y, never Z or X
  (in a real matcher it also breaks the row search, which this model does not describe);
- ``f`` and ``b`` scale the point: ``var(Z) += Z^2 ((sigma_f / f)^2 + (sigma_b / b)^2)``; ``cx`` and ``cy``
  shift X and Y only.

:func:`calibration_jacobian` is the analytic Jacobian ``dg/dtheta`` at ``theta = 0``;
:func:`depth_variance_shares` the linearised variance of Z split into the pixel noise and each parameter.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .stereo import RectifiedStereo

__all__ = ["PARAMETERS", "triangulate_perturbed", "calibration_jacobian", "parameter_covariance",
           "depth_variance_shares", "share_sweep", "share_crossings", "share_summary", "SHARE_DEPTHS_M"]

#: The parameters of ``theta`` with their config keys (``noise.calibration``-style sigmas) and units.
PARAMETERS = (("focal", "sigma_focal_px", "px"), ("baseline", "sigma_baseline_m", "m"), ("cx", "sigma_cx_px", "px"),
              ("cy", "sigma_cy_px", "px"), ("yaw", "sigma_yaw_deg", "deg"), ("pitch", "sigma_pitch_deg", "deg"))


def triangulate_perturbed(rig: RectifiedStereo, pixels, theta) -> np.ndarray:
    """``g(x, theta)`` (module docstring): points ``(N, 3)`` from pixels ``(N, 4)`` and parameters ``(N, 6)``
    or ``(6,)`` (``delta_f, delta_b, delta_cx, delta_cy, psi, phi``; radians for the angles)."""
    x = np.asarray(pixels, dtype=float)
    t = np.broadcast_to(np.asarray(theta, dtype=float), x.shape[:-1] + (6,))
    f, b = rig.focal_px + t[..., 0], rig.baseline_m + t[..., 1]
    cx, cy = rig.cx + t[..., 2], rig.cy + t[..., 3]
    uR = cx + f * np.tan(np.arctan((x[..., 2] - cx) / f) - t[..., 4])
    vR = cy + f * np.tan(np.arctan((x[..., 3] - cy) / f) - t[..., 5])
    d = x[..., 0] - uR
    with np.errstate(divide="ignore", invalid="ignore"):
        Z = np.where(d > 0, f * b / d, np.nan)
    return np.stack([(x[..., 0] - cx) * Z / f, (0.5 * (x[..., 1] + vR) - cy) * Z / f, Z], axis=-1)


def calibration_jacobian(rig: RectifiedStereo, pixels) -> np.ndarray:
    """Analytic ``dg/dtheta`` at ``theta = 0``, shape ``(N, 3, 6)`` (the angles per radian)."""
    x = np.asarray(pixels, dtype=float)
    P = rig.triangulate(x)
    X, Y, Z = P[..., 0], P[..., 1], P[..., 2]
    f, b = rig.focal_px, rig.baseline_m
    d = x[..., 0] - x[..., 2]
    a, c = (x[..., 2] - rig.cx) / f, (x[..., 3] - rig.cy) / f
    dd_psi = f * (1 + a * a)  # d(disparity)/d(psi): the corrected uR moves by -f (1 + a^2) psi
    J = np.zeros(x.shape[:-1] + (3, 6))
    J[..., 0, 0], J[..., 2, 0] = 0.0, Z / f  # X = b (uL - cx) / d does not depend on f; Y neither
    J[..., 0, 1], J[..., 1, 1], J[..., 2, 1] = X / b, Y / b, Z / b
    J[..., 0, 2] = -b / d
    J[..., 1, 3] = -b / d
    J[..., 0, 4], J[..., 1, 4], J[..., 2, 4] = -X / d * dd_psi, -Y / d * dd_psi, -Z / d * dd_psi
    J[..., 1, 5] = -(b / d) * 0.5 * f * (1 + c * c)
    return J


def parameter_covariance(sigmas: dict) -> np.ndarray:
    """The ``(6, 6)`` diagonal covariance of ``theta`` from the sigmas of :data:`PARAMETERS` (degrees converted
    to radians); a missing key is 0, a negative or non-finite one an error naming it."""
    s = []
    known = {k for _, k, _ in PARAMETERS}
    unknown = sorted(set(sigmas) - known)
    if unknown:
        raise ValueError(f"calibration sigmas: unknown key(s) {unknown}; known: {sorted(known)}")
    for _, key, unit in PARAMETERS:
        v = float(sigmas.get(key, 0.0))
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"calibration sigmas: {key} must be a finite number >= 0, got {v!r}")
        s.append(np.deg2rad(v) if unit == "deg" else v)
    return np.diag(np.square(s))


def depth_variance_shares(rig: RectifiedStereo, pixels, cov_pixels, sigmas: dict) -> dict:
    """Linearised ``var(Z)``: the pixel noise's and each parameter's, and each one's share of the total.

    Returns
    -------
    dict with ``var_z_m2`` (N,) the total, ``pixels`` (N,) and one ``(N,)`` entry per parameter name of
    :data:`PARAMETERS`, each a share of the total (they sum to 1).
    """
    x = np.asarray(pixels, dtype=float)
    Jx = rig.jacobian(x)
    var_px = np.einsum("...j,...jk,...k->...", Jx[..., 2, :], np.asarray(cov_pixels, dtype=float), Jx[..., 2, :])
    Jt = calibration_jacobian(rig, x)[..., 2, :]
    S = parameter_covariance(sigmas)
    var_k = Jt**2 * np.diagonal(S)
    total = var_px + var_k.sum(axis=-1)
    out = {"var_z_m2": total, "pixels": var_px / total}
    for j, (name, _, _) in enumerate(PARAMETERS):
        out[name] = var_k[..., j] / total
    return out


def share_sweep(rig: RectifiedStereo, depths_m, sigma_px_by_choice: dict, sigmas: dict) -> pd.DataFrame:
    """Table ``calibration_share``: per sigma choice and depth (on-axis points), the linearised ``var(Z)``
    and the share of the pixel noise and of each parameter; ``calibration`` is the sum of the parameters'."""
    from .estimand import sigma_disparity_px
    from .noise import pixel_covariance

    z = np.asarray(depths_m, dtype=float)
    x = rig.project(np.column_stack([np.zeros_like(z), np.zeros_like(z), z]))
    rows = []
    for choice, s in sigma_px_by_choice.items():
        r = depth_variance_shares(rig, x, pixel_covariance(np.full(z.size, float(s))), sigmas)
        df = pd.DataFrame({"sigma_choice": choice, "sigma_px": float(s), "depth_m": z,
                           "d_over_sigma_d": rig.disparity(x) / sigma_disparity_px(float(s)), "var_z_m2": r["var_z_m2"],
                           "pixels": r["pixels"]})
        for name, _, _ in PARAMETERS:
            df[name] = r[name]
        df["calibration"] = 1 - r["pixels"]
        rows.append(df)
    return pd.concat(rows, ignore_index=True)


def share_crossings(table, levels=(0.1, 0.5)) -> pd.DataFrame:
    """Per sigma choice and level: where the calibration share of ``var(Z)`` crosses it (interpolated in log
    depth): ``depth_m`` and ``d_over_sigma_d``, and ``side`` (``below``: the share exceeds the level at
    depths below; ``above``; ``every depth``; ``no depth``)."""
    out = []
    for choice, g in table.groupby("sigma_choice", sort=False):
        g = g.sort_values("depth_m")
        z, s, t = g["depth_m"].to_numpy(), g["calibration"].to_numpy(), g["d_over_sigma_d"].to_numpy()
        for lev in levels:
            over = s > lev
            row = {"sigma_choice": choice, "sigma_px": float(g["sigma_px"].iloc[0]), "level": lev,
                   "depth_m": np.nan, "d_over_sigma_d": np.nan}
            if over.all() or not over.any():
                row["side"] = "every depth" if over.all() else "no depth"
            else:
                k = int(np.flatnonzero(over[1:] != over[:-1])[0])
                w = (lev - s[k]) / (s[k + 1] - s[k])
                row["depth_m"] = float(np.exp(np.log(z[k]) + w * np.log(z[k + 1] / z[k])))
                row["d_over_sigma_d"] = float(np.exp(np.log(t[k]) + w * np.log(t[k + 1] / t[k])))
                row["side"] = "below" if over[k] else "above"
            out.append(row)
    return pd.DataFrame(out)


#: Depths of the calibration_share table's columns.
SHARE_DEPTHS_M = (2.0, 10.0, 50.0)


def share_summary(share: pd.DataFrame, depths=None) -> pd.DataFrame:
    """Per sigma choice: the calibration share at a few depths, the largest parameter at the nearest depth and
    the crossings of 10 % and 50 % (:func:`share_crossings`): the ``calibration_share`` table's rows."""
    cross = share_crossings(share).set_index(["sigma_choice", "level"])
    rows = []
    for choice, g in share.groupby("sigma_choice", sort=False):
        g = g.sort_values("depth_m")
        row = {"sigma_choice": choice, "sigma_px": float(g["sigma_px"].iloc[0])}
        for z in depths or SHARE_DEPTHS_M:
            row[f"share_at_{z:g}m"] = float(np.interp(np.log(z), np.log(g["depth_m"]), g["calibration"]))
        near = g.iloc[0]
        row["largest_parameter_near"] = max((p for p, _, _ in PARAMETERS), key=lambda p: near[p])
        for lev in (0.1, 0.5):
            c = cross.loc[(choice, lev)]
            row[f"depth_{int(100 * lev)}pct_m"] = c["depth_m"]
            row[f"d_over_sigma_d_{int(100 * lev)}pct"] = c["d_over_sigma_d"]
            row[f"side_{int(100 * lev)}pct"] = c["side"]
        rows.append(row)
    return pd.DataFrame(rows)
