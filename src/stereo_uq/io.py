"""Parquet tables: one schema per table, atomic writes, checked reads.

Every file carries key-value metadata ``stereo_uq.table`` (the table name),
``stereo_uq.schema_version``, ``stereo_uq.provenance`` (JSON: config hash,
seed, package versions and whatever the writer adds). Reading checks that the
file is readable Parquet, names the expected table, and has the expected
columns with the expected types; anything else raises :class:`CorruptTableError`
naming the file. Writes go to a temporary file in the destination folder and
are renamed into place, so a killed job never leaves a readable partial file.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import platform
import tempfile
from importlib import metadata as importlib_metadata
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .metrics import METRIC_COLUMNS
from .regime import CURVE_LEVELS, level_column

__all__ = [
    "CorruptTableError",
    "SCHEMAS",
    "SCHEMA_VERSION",
    "COV_PAIRS",
    "AXES",
    "atomic_path",
    "write_table",
    "read_table",
    "config_hash",
    "config_sha256",
    "effective_config",
    "package_versions",
    "provenance",
    "cov_to_columns",
    "cov_from_columns",
    "cov_columns",
    "vec_columns",
    "load_tables",
]

SCHEMA_VERSION = "8"  # 4: every table has a schema; 5: real-data tables; 6: regime_curves; 7: calibration_share;
# 8: regime_curves keyed by noise_model and corr_u, calibration_rigs, regime_invariance
AXES = ("x", "y", "z")
#: Upper-triangle pairs of a 3x3 covariance, in the stored column order.
COV_PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


class CorruptTableError(ValueError):
    """A Parquet file is unreadable, truncated, or not the table it should be."""


def vec_columns(prefix: str, unit: str = "m") -> list[str]:
    return [f"{prefix}_{a}_{unit}" for a in AXES]


def cov_columns(prefix: str, unit: str = "m2") -> list[str]:
    return [f"{prefix}_{AXES[i]}{AXES[j]}_{unit}" for i, j in COV_PAIRS]


def cov_to_columns(cov: np.ndarray, prefix: str, unit: str = "m2") -> dict[str, np.ndarray]:
    """``(N, 3, 3)`` -> the 6 upper-triangle columns ``{prefix}_xx_{unit}``, ..."""
    return {name: cov[:, i, j] for name, (i, j) in zip(cov_columns(prefix, unit), COV_PAIRS)}


def cov_from_columns(df: pd.DataFrame, prefix: str, unit: str = "m2") -> np.ndarray:
    """Inverse of :func:`cov_to_columns`: rebuild symmetric ``(N, 3, 3)``."""
    N = len(df)
    C = np.empty((N, 3, 3))
    for name, (i, j) in zip(cov_columns(prefix, unit), COV_PAIRS):
        C[:, i, j] = C[:, j, i] = df[name].to_numpy(dtype=float)
    return C


def _f(names):
    return [(n, pa.float64()) for n in names]


def _i(names):
    return [(n, pa.int64()) for n in names]


def _s(names):
    return [(n, pa.string()) for n in names]


def _b(names):
    return [(n, pa.bool_()) for n in names]


_STATS = _i(["count", "rejected"]) + _f(vec_columns("mean")) + _f(cov_columns("m2"))
#: The moment metrics of :func:`stereo_uq.metrics.metrics_with_uncertainty`: each of
#: :data:`stereo_uq.metrics.METRIC_COLUMNS` with its jackknife ``_se``, then the two errors in s.e. units.
_MOMENT_METRICS = _f([c + s for s in ("", "_se") for c in METRIC_COLUMNS] + ["mean_err_z_in_se", "mean_err_mahal_in_se"])
#: One row of :func:`stereo_uq.regime.trust_thresholds`, with the depths of :func:`stereo_uq.regime.regime_table`.
_THRESHOLD = (_s(["method", "variant", "criterion", "role"]) + _f(["limit", "threshold", "threshold_low", "threshold_high"])
              + _s(["status"]) + _f(["range_min", "range_max", "depth_m", "depth_low_m", "depth_high_m"]))

SCHEMAS: dict[str, list[tuple[str, pa.DataType]]] = {
    "scene": [("scenario", pa.string()), ("sweep", pa.string()), ("sweep_value", pa.float64()), ("point_id", pa.int64())]
    + _f(["x_true_m", "y_true_m", "z_true_m", "focal_px", "baseline_m", "cx_px", "cy_px", "sigma_px",
          "corr_u", "corr_v", "vergence_deg"])
    + _f(["k1", "k2", "p1", "p2", "k3"])
    + [("geometry", pa.string())]
    + _f(["uL_px", "vL_px", "uR_px", "vR_px", "disparity_px", "sigma_disparity_px", "d_over_sigma_d"]),
    "mc_shard": [("point_id", pa.int64()), ("block", pa.int64())] + _STATS,
    "mc_shard_cv": [("point_id", pa.int64()), ("block", pa.int64())] + _STATS + _i(["drawn"])
    + _f(vec_columns("cv_u")) + _f(cov_columns("cv_u2")),
    "mc_groups": [("point_id", pa.int64()), ("group", pa.int64())] + _f(vec_columns("loo_mean"))
    + _f(cov_columns("loo_cov")),
    "montecarlo": [("point_id", pa.int64())]
    + _i(["n_used", "n_rejected"])
    + _f(["rejected_fraction"])
    + _f(vec_columns("mean"))
    + _f(cov_columns("cov"))
    + _f(vec_columns("mean_se"))
    + _f(cov_columns("cov_se"))
    + _f(vec_columns("std_se"))
    + _f(["var_z_rel_se"])
    + [("moments_unstable", pa.bool_()), ("estimator", pa.string())]
    + _f(["variance_reduction_var_z", "variance_reduction_mean_z"]),
    "propagated": [("point_id", pa.int64()), ("method", pa.string()), ("variant", pa.string()),
                   ("representation", pa.string())]
    + _f(vec_columns("mean"))
    + _f(cov_columns("cov"))
    + _f(["seconds_per_point"])
    + [("valid", pa.bool_()), ("failure", pa.string())],
    # pipeline.scene_metrics: point x method, in the order that function builds its columns
    "metrics": _s(["scenario"]) + _i(["point_id"]) + _s(["sweep"]) + _f(["sweep_value"]) + _s(["geometry"])
    + _f(["x_true_m", "z_true_m", "d_over_sigma_d", "sigma_px", "baseline_m", "focal_px"])
    + _s(["method", "variant", "representation"])
    + _MOMENT_METRICS
    + _f(["coverage", "coverage_se", "hellinger_exact", "hellinger_exact_se"]) + _b(["hellinger_available"])
    + _f(["hellinger_exact_mc_gaussian", "hellinger_exact_mc_gaussian_se"]) + _b(["method_valid"])
    + _f(["coverage_level"]) + _i(["coverage_samples"])
    + _f(["estimand_d_min_px", "mc_mean_z_m", "mc_mean_z_se_m", "mc_std_z_m", "mc_std_z_se_m", "method_mean_z_m",
          "method_std_z_m", "rejected_fraction"]) + _b(["moments_unstable"])
    + _f(["depth_q025_m", "depth_median_m", "depth_q975_m"]) + _b(["ref_available"])
    + _f(["ref_mean_z_m", "ref_std_z_m", "ref_rejected_fraction", "mc_minus_ref_z_in_se", "mc_minus_ref_std_z_in_se",
          "inv_depth_mean_per_m", "inv_depth_std_per_m"]),
    "regime": _THRESHOLD,
    "estimand_sensitivity": _f(["d_min_px"]) + _THRESHOLD + _f(["removed_fraction_max"]),
    "ut_parameters": _i(["point_id"]) + _f(["z_true_m", "d_over_sigma_d", "alpha", "beta", "kappa"])
    + _b(["moments_unstable", "method_valid"]) + _MOMENT_METRICS,
    # stereo_uq.realdata: every candidate feature of every scale (rejected ones with NaN measurements)
    "realdata_matches": _i(["scale"]) + _f(["x_px", "y_px", "d_measured_px", "d_true_px", "z_true_m", "error_px",
                                            "ncc", "peak_ratio"])
    + _b(["near_occlusion", "accepted"]) + _s(["reason"]),
    # stereo_uq.curves: coverage at every tabulated level and the exact Hellinger distance against d / sigma_d
    "regime_curves": _s(["method", "variant"]) + _f(["d_over_sigma_d"]) + _b(["method_valid"]) + _i(["samples"])
    + _f([c for v in CURVE_LEVELS for c in (level_column(v), level_column(v, True))])
    + _f(["hellinger_exact", "hellinger_exact_se", "d_min_over_sigma_d"]) + _s(["noise_model"]) + _f(["corr_u"]),
    # stereo_uq.curves.invariance_table: how far the thresholds move with the quantities the curves ignore
    "regime_invariance": _s(["quantity", "treatment", "method", "criterion"]) + _f(
        ["value", "limit", "k_base", "k", "shift_rel", "interval_rel"]),
    # stereo_uq.calibration_uq.share_sweep: per sigma choice and depth, the shares of var(Z)
    "calibration_share": _s(["sigma_choice"]) + _f(["sigma_px", "depth_m", "d_over_sigma_d", "var_z_m2", "pixels",
                                                    "focal", "baseline", "cx", "cy", "yaw", "pitch", "calibration"]),
    "calibration_rigs": _s(["sigma_choice"]) + _f(["sigma_px"]) + _i(["rig"]) + _f(
        ["depth_m", "d_over_sigma_d", "systematic_error_m", "sigma_z_pixel_m", "sigma_z_ensemble_m"]) + _i(["samples"])
    + _f(["coverage_pixel", "coverage_ensemble", "interval_coverage_pixel", "interval_coverage_ensemble", "theta_focal",
          "theta_baseline", "theta_cx", "theta_cy", "theta_yaw", "theta_pitch", "coverage_level"]),
    "realdata_coverage": _s(["method", "sigma_choice"]) + _i(["scale"]) + _f(["sigma_d_px", "coverage", "coverage_se"])
    + _i(["matches"]),
}


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """Context manager yielding a temporary path beside ``path``; renamed onto it on success.

    A writer killed midway leaves only a hidden ``.NAME.*.tmp`` file, never a partial
    ``path``; such leftovers are removed by the next write of the same file.
    """
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    for stale in dest.parent.glob(f".{dest.name}.*.tmp"):
        stale.unlink(missing_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, dest)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def package_versions() -> dict[str, str]:
    """Versions of the packages that determine results."""
    out = {"python": platform.python_version()}
    for pkg in ("stereo_uq", "numpy", "scipy", "pandas", "pyarrow", "snakemake", "matplotlib"):
        try:
            out[pkg] = importlib_metadata.version(pkg.replace("_", "-"))
        except importlib_metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def config_hash(config: dict) -> str:
    """SHA-256 (first 16 hex digits) of the canonical JSON of ``config``."""
    blob = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def effective_config(config: dict) -> dict:
    """The config a run used, as recorded: everything but the test-suite's fault injection (``testing``)."""
    return {k: v for k, v in config.items() if k != "testing"}


def config_sha256(config: dict) -> str:
    """SHA-256 (64 hex digits) of the canonical JSON of the effective config (:func:`effective_config`);
    ``results/provenance/config-<first 16 digits>.json`` holds that config."""
    blob = json.dumps(effective_config(config), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


def provenance(params: dict | None = None, run_config: dict | None = None, **extra) -> dict:
    """Provenance record of a table: package versions; with ``run_config`` (a rule script's
    ``snakemake.config``) the ``config_sha256`` of the whole effective config and the root ``seed``;
    ``params_hash`` of the writer's own parameters; and ``extra``."""
    rec = {"package_versions": package_versions()}
    if params is not None:
        rec["params_hash"] = config_hash(params)
        rec["seed"] = params.get("seed")
    if run_config is not None:
        rec["config_sha256"] = config_sha256(run_config)
        rec["seed"] = run_config.get("seed")
    rec.update(extra)
    return rec


def write_table(df: pd.DataFrame, path, table: str, prov: dict | None = None) -> None:
    """Write ``df`` atomically as Parquet table ``table`` with provenance metadata.

    ``table`` must be a key of :data:`SCHEMAS`, and the columns exactly the schema's
    (extra columns are an error, missing columns are an error); they are written in the
    schema's order and types.
    """
    if table not in SCHEMAS:
        raise ValueError(f"unknown table {table!r}: every table needs a schema in stereo_uq.io.SCHEMAS "
                         f"(known: {sorted(SCHEMAS)})")
    want = [n for n, _ in SCHEMAS[table]]
    missing = [c for c in want if c not in df.columns]
    extra = [c for c in df.columns if c not in want]
    if missing or extra:
        raise ValueError(f"table {table!r}: missing columns {missing}, unexpected columns {extra}")
    at = pa.Table.from_pandas(df[want], schema=pa.schema(SCHEMAS[table]), preserve_index=False)
    meta = {
        b"stereo_uq.table": table.encode(),
        b"stereo_uq.schema_version": SCHEMA_VERSION.encode(),
        b"stereo_uq.provenance": json.dumps(prov or {}, sort_keys=True, default=str).encode(),
    }
    at = at.replace_schema_metadata({**(at.schema.metadata or {}), **meta})
    with atomic_path(path) as tmp:
        pq.write_table(at, tmp, compression="zstd")


def read_table(path, table: str) -> tuple[pd.DataFrame, dict]:
    """Read and check a table written by :func:`write_table`.

    Returns
    -------
    df : pandas.DataFrame
    provenance : dict

    Raises
    ------
    CorruptTableError
        If the file is missing, unreadable or truncated, names another table,
        or lacks a column of the schema.
    """
    if table not in SCHEMAS:
        raise ValueError(f"unknown table {table!r} (known: {sorted(SCHEMAS)})")
    path = Path(path)
    if not path.exists():
        raise CorruptTableError(f"{path}: file does not exist")
    try:
        pf = pq.ParquetFile(path)
        at = pf.read()
    except (pa.ArrowException, OSError) as exc:
        raise CorruptTableError(f"{path}: not a readable Parquet file ({exc})") from None
    meta = at.schema.metadata or {}
    got = meta.get(b"stereo_uq.table", b"").decode()
    if got != table:
        raise CorruptTableError(f"{path}: expected a {table!r} table, metadata says {got or 'nothing'!r}")
    if meta.get(b"stereo_uq.schema_version", b"").decode() != SCHEMA_VERSION:
        raise CorruptTableError(f"{path}: schema version {meta.get(b'stereo_uq.schema_version')!r}, "
                                f"expected {SCHEMA_VERSION}")
    for field in pa.schema(SCHEMAS[table]):
        if field.name not in at.schema.names:
            raise CorruptTableError(f"{path}: column {field.name!r} is missing")
        if not at.schema.field(field.name).type.equals(field.type):
            raise CorruptTableError(
                f"{path}: column {field.name!r} has type {at.schema.field(field.name).type}, expected {field.type}"
            )
    prov = json.loads(meta.get(b"stereo_uq.provenance", b"{}").decode() or "{}")
    return at.to_pandas(), prov


def load_tables(paths, table: str) -> pd.DataFrame:
    """Read (and check) several files of one table with :func:`read_table` and concatenate them."""
    return pd.concat([read_table(p, table)[0] for p in paths], ignore_index=True)
