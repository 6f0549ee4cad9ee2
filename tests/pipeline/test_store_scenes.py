import numpy as np
import pandas as pd
import pytest
from testdata import KITTI

from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.groundtruth.seeding import scenario_key
from stereo_uq.pipeline import schemas
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.scenes import build_scene, sweep_values

CONFIG = {
    "seed": 1,
    "rig": {"focal_px": KITTI["focal_px"], "baseline_m": KITTI["baseline_m"], "cx": KITTI["cx"], "cy": KITTI["cy"],
            "image_width_px": 1242, "image_height_px": 375, "distortion": [0, 0, 0, 0, 0], "vergence_deg": 0.0},
    "noise": {"sigma_px": 0.5, "corr_u": 0.0, "corr_v": 0.0},
    "defaults": {"depth_m": 20.0, "lateral_m": 0.0, "height_m": 0.0},
    "scenarios": {"depth": {"sweep": "depth_m", "values": {"start": 2, "stop": 120, "num": 5, "spacing": "log"}},
                  "wide": {"sweep": "lateral_m", "values": [0.0, 50.0]}},
}


def _mc_frame(n=3):
    cols = {name: (np.arange(n) if t == io.pa.int64() else np.linspace(0, 1, n)) for name, t in schemas.SCHEMAS["mc_shard"]}
    return pd.DataFrame(cols)


def test_round_trip_with_provenance(tmp_path):
    df = _mc_frame()
    p = tmp_path / "a" / "shard.parquet"
    io.write_table(df, p, "mc_shard", io.provenance({"block": 4}, run_config=CONFIG, shard=0))
    back, prov = io.read_table(p, "mc_shard")
    pd.testing.assert_frame_equal(back, df)
    assert prov["params_hash"] == io.config_hash({"block": 4}) and prov["seed"] == 1 and prov["shard"] == 0
    assert prov["config_sha256"] == io.config_sha256(CONFIG) and len(prov["config_sha256"]) == 64
    assert prov["package_versions"]["numpy"] == np.__version__
    assert [f.name for f in p.parent.iterdir()] == ["shard.parquet"]  # no temp file left


def test_truncated_and_foreign_files_are_detected(tmp_path):
    p = tmp_path / "shard.parquet"
    io.write_table(_mc_frame(), p, "mc_shard")
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(io.CorruptTableError, match="shard.parquet: not a readable Parquet"):
        io.read_table(p, "mc_shard")
    io.write_table(_mc_frame(), p, "mc_shard")
    with pytest.raises(io.CorruptTableError, match="expected a 'montecarlo' table"):
        io.read_table(p, "montecarlo")
    pd.DataFrame({"x": [1.0]}).to_parquet(p)
    with pytest.raises(io.CorruptTableError, match="metadata says 'nothing'"):
        io.read_table(p, "mc_shard")
    with pytest.raises(io.CorruptTableError, match="does not exist"):
        io.read_table(tmp_path / "nope.parquet", "mc_shard")


def test_schema_enforced_on_write_and_failed_write_leaves_nothing(tmp_path):
    with pytest.raises(ValueError, match="missing columns"):
        io.write_table(_mc_frame().drop(columns=["count"]), tmp_path / "x.parquet", "mc_shard")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(RuntimeError, match="killed"):
        with io.atomic_path(tmp_path / "y.parquet") as tmp:
            tmp.write_text("partial")
            raise RuntimeError("killed")
    assert list(tmp_path.iterdir()) == []


def test_every_table_has_a_schema(tmp_path):
    """Each table a rule script writes has a schema: checked on write and on read (a wrong type is caught)."""
    import re
    from pathlib import Path

    scripts = Path(__file__).resolve().parents[2] / "scripts"
    written = set()
    for p in scripts.glob("*.py"):
        written |= set(re.findall(r'write_table\([^)]*?"([a-z_]+)"', p.read_text(), flags=re.S))
    written |= {"mc_shard", "mc_shard_cv"}  # montecarlo_shard.py names its table through shard_table(estimator)
    assert {"metrics", "regime", "ut_parameters", "estimand_sensitivity", "scene", "propagated"} <= written
    assert written <= set(schemas.SCHEMAS), written - set(schemas.SCHEMAS)
    with pytest.raises(ValueError, match="unknown table 'nonsense': every table needs a schema"):
        io.write_table(pd.DataFrame({"x": [1.0]}), tmp_path / "n.parquet", "nonsense")
    with pytest.raises(ValueError, match="unknown table 'nonsense'"):
        io.read_table(tmp_path / "n.parquet", "nonsense")
    df = pd.DataFrame({n: ["x"] if t == io.pa.string() else [1.0] for n, t in schemas.SCHEMAS["regime"]})
    io.write_table(df, tmp_path / "r.parquet", "regime")
    back, _ = io.read_table(tmp_path / "r.parquet", "regime")
    assert list(back.columns) == [n for n, _ in schemas.SCHEMAS["regime"]]
    df["threshold"] = "not a number"
    with pytest.raises((ValueError, TypeError, io.pa.ArrowException)):
        io.write_table(df, tmp_path / "r2.parquet", "regime")
    at = io.pq.read_table(tmp_path / "r.parquet")  # a table whose column type drifted is refused on read
    i = at.schema.get_field_index("status")
    io.pq.write_table(at.set_column(i, "status", io.pa.array([3.0])), tmp_path / "r3.parquet")
    with pytest.raises(io.CorruptTableError, match="column 'status' has type double, expected string"):
        io.read_table(tmp_path / "r3.parquet", "regime")


def test_scene_contents():
    df = build_scene("depth", CONFIG)
    assert len(df) == 5 and [c for c, _ in schemas.SCHEMAS["scene"]] == list(df.columns)
    np.testing.assert_allclose(df["z_true_m"], np.geomspace(2, 120, 5))
    np.testing.assert_allclose(df["disparity_px"], KITTI["focal_px"] * KITTI["baseline_m"] / df["z_true_m"])
    np.testing.assert_allclose(df["d_over_sigma_d"], df["disparity_px"] / (0.5 * np.sqrt(2)))


def test_scene_rejects_points_outside_the_image():
    with pytest.raises(ValueError, match=r"scenarios.wide: point 1 \(lateral_m = 50\) projects outside"):
        build_scene("wide", CONFIG)
    cfg = {**CONFIG, "scenarios": {"behind": {"sweep": "depth_m", "values": [-5.0]}}}
    with pytest.raises(ValueError, match="behind a camera"):
        build_scene("behind", cfg)


def test_pixel_covariance_and_helpers():
    C = pixel_covariance(np.array([0.5, 2.0]), corr_u=0.4)
    assert C.shape == (2, 4, 4)
    sd2 = C[:, 0, 0] + C[:, 2, 2] - 2 * C[:, 0, 2]
    np.testing.assert_allclose(sd2, 2 * np.array([0.25, 4.0]) * (1 - 0.4))
    with pytest.raises(ValueError, match="sigma_px"):
        pixel_covariance(np.array([0.0]))
    with pytest.raises(ValueError, match="correlations"):
        pixel_covariance(np.array([1.0]), corr_u=1.0)
    assert scenario_key("depth") == scenario_key("depth") != scenario_key("noise")
    np.testing.assert_allclose(sweep_values({"start": 1, "stop": 3, "num": 3}), [1, 2, 3])


def test_tune_allocator_changes_no_result(stereo):
    from stereo_uq import tune_allocator
    from stereo_uq.groundtruth import montecarlo as mc

    mu = stereo.project(np.array([[1.0, 0.0, 30.0]]))
    cov = pixel_covariance(np.array([0.5]))
    before = mc.moments(stereo.triangulate, mu, cov, 20_000, seed=3, block_size=4096)
    import platform

    assert tune_allocator() is (platform.libc_ver()[0] == "glibc")  # applied exactly where glibc's mallopt exists
    after = mc.moments(stereo.triangulate, mu, cov, 20_000, seed=3, block_size=4096)
    assert np.array_equal(before.cov, after.cov)
