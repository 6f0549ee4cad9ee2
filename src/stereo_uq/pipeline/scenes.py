"""Synthetic stereo scenes: one row per point, every parameter resolved.

A *scenario* sweeps one point parameter over a list of values and takes every
other parameter from the config defaults (optionally overridden by the
scenario's ``set``). Point parameters (:data:`POINT_PARAMS`):

- ``depth_m``, ``lateral_m``, ``height_m``: the true point ``(X, Y, Z)`` in the
  rig frame (left camera at the origin, metres);
- ``sigma_px``: pixel noise standard deviation, the same on uL, vL, uR, vR;
- ``corr_u`` / ``corr_v``: correlation of the noise of uL with uR / vL with vR;
- ``baseline_m``, ``focal_px``, ``vergence_deg``: the rig.

Points outside either image or behind a camera raise ``ValueError`` naming
the scenario and the value: a scene never drops points silently.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.geometry.models import DEFAULT_GEOMETRY, GEOMETRIES, build_model
from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.geometry.rectified import RectifiedStereo

__all__ = [
    "RIG_COLUMNS", "scene_inputs", "rig_groups", "POINT_PARAMS", "sweep_values", "resolve_points", "build_scene",
    "model_of",
]

#: Columns of a scene table that define its rig: rows that agree on all of them share one model.
RIG_COLUMNS = ["geometry", "focal_px", "baseline_m", "cx_px", "cy_px", "vergence_deg", "k1", "k2", "p1", "p2", "k3"]


POINT_PARAMS = ("depth_m", "lateral_m", "height_m", "sigma_px", "corr_u", "corr_v", "baseline_m", "focal_px", "vergence_deg")


def sweep_values(spec) -> np.ndarray:
    """Values of a sweep: a list, or ``{start, stop, num, spacing: linear|log}``."""
    if isinstance(spec, dict):
        start, stop, num = float(spec["start"]), float(spec["stop"]), int(spec["num"])
        if spec.get("spacing", "linear") == "log":
            return np.geomspace(start, stop, num)
        return np.linspace(start, stop, num)
    return np.asarray(spec, dtype=float)


def resolve_points(name: str, scenario: dict, config: dict) -> pd.DataFrame:
    """Per-point parameters of one scenario (one row per sweep value)."""
    rig, noise, dflt = config["rig"], config["noise"], config["defaults"]
    base = {
        "depth_m": dflt["depth_m"],
        "lateral_m": dflt["lateral_m"],
        "height_m": dflt["height_m"],
        "sigma_px": noise["sigma_px"],
        "corr_u": noise.get("corr_u", 0.0),
        "corr_v": noise.get("corr_v", 0.0),
        "baseline_m": rig["baseline_m"],
        "focal_px": rig["focal_px"],
        "vergence_deg": rig.get("vergence_deg", 0.0),
    }
    base.update(scenario.get("set", {}))
    sweep = scenario["sweep"]
    if sweep not in POINT_PARAMS:
        raise ValueError(f"scenarios.{name}.sweep must be one of {POINT_PARAMS}, got {sweep!r}")
    values = sweep_values(scenario["values"])
    if values.size == 0:
        raise ValueError(f"scenarios.{name}.values is empty")
    rows = []
    for v in values:
        row = dict(base)
        row[sweep] = float(v)
        rows.append(row)
    df = pd.DataFrame(rows)
    df.insert(0, "sweep_value", values)
    return df


def model_of(row) -> object:
    """The :class:`~stereo_uq.geometry.models.Model` of one scene row (a mapping or pandas row)."""
    return build_model(
        row["geometry"], row["focal_px"], row["baseline_m"], row["cx_px"], row["cy_px"],
        dist=(row["k1"], row["k2"], row["p1"], row["p2"], row["k3"]), vergence_deg=row["vergence_deg"],
    )


def build_scene(name: str, config: dict) -> pd.DataFrame:
    """The scene table of scenario ``name`` (columns of :data:`stereo_uq.pipeline.schemas.SCHEMAS` ``["scene"]``).

    Raises
    ------
    ValueError
        If a point is behind a camera or projects outside an image, naming the
        scenario, the swept variable and its value.
    """
    scenario = config["scenarios"][name]
    rig = config["rig"]
    geometry = scenario.get("geometry", DEFAULT_GEOMETRY)
    if geometry not in GEOMETRIES:
        raise ValueError(f"scenarios.{name}.geometry must be one of {GEOMETRIES}, got {geometry!r}")
    pts = resolve_points(name, scenario, config)
    dist = list(rig.get("distortion", [0.0] * 5)) + [0.0] * (5 - len(rig.get("distortion", [])))
    W, H = rig["image_width_px"], rig["image_height_px"]
    out = []
    for pid, p in enumerate(pts.itertuples(index=False)):
        row = {
            "scenario": name, "sweep": scenario["sweep"], "sweep_value": float(p.sweep_value), "point_id": pid,
            "x_true_m": p.lateral_m, "y_true_m": p.height_m, "z_true_m": p.depth_m,
            "focal_px": p.focal_px, "baseline_m": p.baseline_m, "cx_px": float(rig["cx"]), "cy_px": float(rig["cy"]),
            "sigma_px": p.sigma_px, "corr_u": p.corr_u, "corr_v": p.corr_v, "vergence_deg": p.vergence_deg,
            "k1": dist[0], "k2": dist[1], "p1": dist[2], "p2": dist[3], "k3": dist[4], "geometry": geometry,
        }
        where = f"scenarios.{name}: point {pid} ({scenario['sweep']} = {p.sweep_value:g})"
        model = model_of(row)
        X = np.array([[p.lateral_m, p.height_m, p.depth_m]])
        try:
            pix = model.project(X)[0]
        except ValueError as exc:
            raise ValueError(f"{where} is behind a camera: {exc}") from None
        u, v = pix[[0, 2]], pix[[1, 3]]
        if not (np.all(u >= 0) and np.all(u < W) and np.all(v >= 0) and np.all(v < H)):
            raise ValueError(
                f"{where} projects outside the {W}x{H} image at (uL, vL, uR, vR) = {np.round(pix, 1).tolist()}"
            )
        cov = pixel_covariance(p.sigma_px, p.corr_u, p.corr_v)[0]
        rect = model.rectify_pixels(pix[None])[0]
        d = rect[0] - rect[2]
        sd = float(RectifiedStereo.sigma_disparity(cov))
        row.update({"uL_px": pix[0], "vL_px": pix[1], "uR_px": pix[2], "vR_px": pix[3],
                    "disparity_px": d, "sigma_disparity_px": sd, "d_over_sigma_d": d / sd})
        out.append(row)
    return pd.DataFrame(out)


def scene_inputs(scene: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(point_ids (N,), pixel means (N, 4), pixel covariances (N, 4, 4))`` of a scene table."""
    mu = scene[["uL_px", "vL_px", "uR_px", "vR_px"]].to_numpy(dtype=float)
    cov = pixel_covariance(scene["sigma_px"].to_numpy(), scene["corr_u"].to_numpy(), scene["corr_v"].to_numpy())
    return scene["point_id"].to_numpy(dtype=np.int64), mu, cov


def rig_groups(scene: pd.DataFrame):
    """Yield ``(row positions, model)`` for each distinct rig of a scene, in first-appearance order."""
    keys = scene[RIG_COLUMNS].astype(str).agg("|".join, axis=1)
    for key in dict.fromkeys(keys):
        rows = np.flatnonzero((keys == key).to_numpy())
        yield rows, model_of(scene.iloc[rows[0]])
