"""The shipped curves: provenance, agreement with a fresh measurement, the exact invariances they rest on,
and the lookup."""

import numpy as np
import pytest

from stereo_uq.evaluation.thresholds import CURVE_LEVELS, level_column
from stereo_uq.trust import curve_study, curves


@pytest.fixture(scope="module")
def shipped():
    return curves.shipped_curves()


def test_the_shipped_table_carries_its_provenance_and_every_method_and_level(shipped):
    df, prov = shipped
    assert len(prov.get("config_sha256", "")) == 64 and prov["curves"]["samples"] >= 2**20
    assert set(df["method"]) >= {"linearised", "unscented", "cubature", "second_order", "gauss_hermite",
                                 "inverse_depth"}
    for v in CURVE_LEVELS:
        assert level_column(v) in df.columns
    x = np.sort(df["d_over_sigma_d"].unique())
    assert x.min() <= 3.01 and x.max() >= 60 and np.sum((x > 9) & (x < 14)) >= 10  # dense near the crossings


@pytest.mark.parametrize("key", [("gaussian", 0.0), ("gaussian", 0.5), ("student_t:dof=3", 0.0)])
def test_a_fresh_measurement_agrees_with_the_shipped_curves_within_their_errors(shipped, key):
    from stereo_uq.geometry.noise import noise_model

    all_sets, prov = shipped
    df = curves.curves_at(all_sets, key[1], key[0])
    assert df["corr_u"].eq(key[1]).all() and df["noise_model"].eq(key[0]).all()
    ratios = np.sort(df["d_over_sigma_d"].unique())
    pick = ratios[[np.argmin(np.abs(ratios - t)) for t in (5.1, 11.5, 30.0)]]
    noise = noise_model({"model": "student_t", "dof": 3.0}) if key[0] != "gaussian" else None
    fresh = curve_study.measure_curves(pick, 2**16, seed=prov["seed"] + 17, d_min_px=prov["curves"]["d_min_px"],
                                  corr_u=key[1], noise=noise)
    for col, se in ((level_column(0.95), level_column(0.95, True)), ("hellinger_exact", "hellinger_exact_se")):
        a = df[df["d_over_sigma_d"].isin(pick)].sort_values(["method", "d_over_sigma_d"])
        b = fresh.sort_values(["method", "d_over_sigma_d"])
        ok = a["method_valid"].to_numpy() & b["method_valid"].to_numpy()
        # closed-form values (inverse depth's Hellinger) have no Monte Carlo error: allow their rounding
        scale = np.maximum(np.hypot(a[se].to_numpy(), b[se].to_numpy()), 1e-9 * np.abs(a[col].to_numpy()) + 1e-15)
        z = (a[col].to_numpy() - b[col].to_numpy())[ok] / scale[ok]
        assert np.all(np.abs(z) < 4.5), (col, z)


def test_a_lateral_or_vertical_offset_changes_neither_criterion():
    """The offset is a linear shear of the output: same samples, same membership, same Hellinger."""
    from stereo_uq.evaluation.diagnostics import sample_diagnostics
    from stereo_uq.groundtruth.blocks import iter_blocks
    from stereo_uq.pipeline.metrics_stage import Gaussians
    from stereo_uq.pipeline.scenes import rig_groups, scene_inputs
    from stereo_uq.pipeline.stages import propagate_scene
    from stereo_uq.trust.sweeps import sweep_scene

    out = []
    for lat, ht in ((0.0, 0.0), (6.0, -2.0)):
        scene = sweep_scene(718.856, 0.5372, 0.5, [5.0, 11.5], lateral_m=lat, height_m=ht)
        (_, model), = rig_groups(scene)
        pids, mu, cov = scene_inputs(scene)
        g = Gaussians.from_tables([propagate_scene(scene, m, {}) for m in ("linearised", "unscented")])
        d = sample_diagnostics(model.conditioned(0.25), iter_blocks(mu, cov, 2**15, 3, 2**15, point_ids=pids),
                               {k: (g.mean[k], g.cov[k], "cartesian") for k in g.keys}, exact=model.rectified,
                               d_min_px=0.25)
        out.append(d)
    for k in out[0]["coverage"]:
        assert np.abs(out[0]["coverage"][k] - out[1]["coverage"][k]).max() <= 2 / 2**15
        np.testing.assert_allclose(out[0]["hellinger"][k], out[1]["hellinger"][k], rtol=1e-6, atol=1e-9)


def test_lookup_gives_the_sweeps_thresholds_for_any_limits(shipped):
    df, _ = shipped
    thr = curves.lookup_thresholds(df, 0.9, 0.1).set_index(["method", "criterion"])
    k = thr.loc[("linearised", "verdict"), "threshold"]
    assert 10.5 < k < 12.5 and thr.loc[("inverse_depth", "verdict"), "status"] == "trusted over the whole range"
    assert thr.loc[("linearised", "coverage"), "threshold"] == pytest.approx(5.115, abs=0.05)
    # a stricter limit needs a larger d / sigma_d
    strict = curves.lookup_thresholds(df, 0.94, 0.05).set_index(["method", "criterion"])
    assert strict.loc[("linearised", "verdict"), "threshold"] > k
    with pytest.raises(ValueError, match="levels"):
        curves.lookup_thresholds(df, 0.9, 0.1, level=0.93)
    with pytest.raises(ValueError, match="coverage_min must lie in"):
        curves.lookup_thresholds(df, 1.2, 0.1)


def test_anisotropic_and_v_correlated_noise_change_neither_criterion():
    """sigma_v only scales v_bar: the same samples map by a linear output map, so coverage and Hellinger are
    the same to rounding; corr_v changes var(v_bar) too, but not sample by sample: equal within MC error."""
    r = [5.0, 11.5]
    base = curve_study.measure_curves(r, 2**15, 5)
    for kw, exact in (({"v_scale": 2.5}, True), ({"v_scale": 0.4}, True), ({"corr_v": 0.9}, False)):
        other = curve_study.measure_curves(r, 2**15, 5, **kw)
        for col, se in ((level_column(0.95), level_column(0.95, True)), ("hellinger_exact", "hellinger_exact_se")):
            a, b = base[col].to_numpy(), other[col].to_numpy()
            if exact:
                np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-7, err_msg=f"{kw} {col}")  # H ~ sqrt(rounding)
            else:
                tol = 4.5 * np.hypot(base[se], other[se]).to_numpy() + 1e-7
                assert np.all(np.abs(b - a) <= tol), (kw, col)


def test_corr_u_moves_the_sigma_point_methods_only():
    """At fixed d/sigma_d, corr_u is an output map for the truth, linearisation, second order and inverse
    depth (curves docstring); the UT's Cholesky steps in d change with it, and its Hellinger distance moves by
    many standard errors at corr_u = 0.9."""
    r = [4.5, 6.0]
    base = curve_study.measure_curves(r, 2**17, 9)
    corr = curve_study.measure_curves(r, 2**17, 9, corr_u=0.9)
    assert np.allclose(corr["d_min_over_sigma_d"], base["d_min_over_sigma_d"])  # sigma_d kept
    for method, moves in (("linearised", False), ("second_order", False), ("unscented", True)):
        a, b = (t[t["method"] == method] for t in (base, corr))
        z = (b["hellinger_exact"].to_numpy() - a["hellinger_exact"].to_numpy()) / np.hypot(
            a["hellinger_exact_se"], b["hellinger_exact_se"]).to_numpy()
        assert (np.abs(z).max() > 6) if moves else (np.abs(z).max() < 4.5), (method, z)


def test_curves_at_interpolates_in_corr_u_and_refuses_outside(shipped):
    df, _ = shipped
    lo, hi = curves.corr_u_range(df)
    assert lo < 0 < 0.5 <= hi
    a, b = curves.curves_at(df, 0.0), curves.curves_at(df, 0.5)
    mid = curves.curves_at(df, 0.25)
    col = level_column(0.95)
    np.testing.assert_allclose(mid[col], 0.5 * (a[col].to_numpy() + b[col].to_numpy()), rtol=1e-12)
    with pytest.raises(ValueError, match=r"outside the curves' range"):
        curves.curves_at(df, 0.99)
    with pytest.raises(ValueError, match="no noise model 'laplace'"):
        curves.curves_at(df, 0.0, "laplace")
    t = curves.lookup_thresholds(df, 0.9, 0.1, corr_u=0.25).set_index(["method", "criterion"])
    t0 = curves.lookup_thresholds(df, 0.9, 0.1, corr_u=0.0).set_index(["method", "criterion"])
    t5 = curves.lookup_thresholds(df, 0.9, 0.1, corr_u=0.5).set_index(["method", "criterion"])
    k = [x.loc[("linearised", "verdict"), "threshold"] for x in (t0, t, t5)]
    assert min(k[0], k[2]) - 0.3 <= k[1] <= max(k[0], k[2]) + 0.3


def test_the_ship_rule_writes_the_file_the_library_reads():
    """`snakemake ship_regime_curves` must replace the curves advise looks up, wherever the package keeps them."""
    import re
    from pathlib import Path

    from stereo_uq.trust.curves import SHIPPED

    root = Path(__file__).resolve().parents[2]
    rule = (root / "workflow" / "rules" / "metrics.smk").read_text().split("rule ship_regime_curves:", 1)[1]
    out = re.search(r'shipped="([^"]+)"', rule).group(1)
    assert (root / out).resolve() == SHIPPED.resolve()


def test_the_shipped_curves_carry_the_hash_of_the_code_that_measured_them(monkeypatch, capsys, tmp_path):
    """Issue 37: the shipped file records the measuring code's hash; advise warns when the installed code differs,
    and not when it is the same. The hash is of curve_measure and its import closure: an edit there changes it (and
    not an edit of the lookup, trust/curves.py)."""
    import shutil

    from stereo_uq.cli.main import main
    from stereo_uq.core.sourcehash import package_root
    from stereo_uq.trust import curves as cv

    df, prov = cv.shipped_curves()
    assert len(prov["measuring_code_sha256"]) == 64 and "re-measured" in prov["measuring_code_note"]
    def edited(name, rel):  # a fresh copy per state: the hashes are cached per file for a process
        copy = tmp_path / name / "stereo_uq"
        shutil.copytree(package_root(), copy, ignore=shutil.ignore_patterns("__pycache__"))
        if rel:
            (copy / rel).write_text((copy / rel).read_text() + "\n# an edit\n")
        return cv.measuring_code_sha256(copy)

    assert edited("same", None) == cv.measuring_code_sha256()
    assert edited("mc", "groundtruth/montecarlo.py") != cv.measuring_code_sha256()  # measure_curves draws with it
    assert edited("cli", "cli/noise.py") == cv.measuring_code_sha256()  # outside the closure
    assert edited("lookup", "trust/curves.py") == cv.measuring_code_sha256()
    flags = ["advise", "--focal-px", "718.9", "--baseline-m", "0.54", "--sigma-px", "0.5"]
    for stamped, warned in ((cv.measuring_code_sha256(), False), ("0" * 64, True), (None, True)):
        p = {k: v for k, v in prov.items() if k != "measuring_code_sha256"}
        if stamped:
            p["measuring_code_sha256"] = stamped
        monkeypatch.setattr(cv, "_read_shipped", lambda p=p: (df, p))
        assert main(flags) == 0
        err = capsys.readouterr().err
        assert ("warning: the shipped curves" in err) is warned, err
        assert (cv.curves_code_note() != "") is warned


def test_the_lookup_memo_never_answers_from_a_changed_table():
    """curves_at memoises what it derives from the shipped curves: a caller's table changed in place is looked up
    afresh, and changing a result handed out does not change the next one."""
    from stereo_uq.trust.curves import curves_at, shipped_curves, shipped_frame

    mine = shipped_curves()[0]
    a = curves_at(mine, 0.0, "gaussian", 0.5, 6, 0.007)
    mine["hellinger_exact"] *= 2.0  # in place, the same object
    b = curves_at(mine, 0.0, "gaussian", 0.5, 6, 0.007)
    assert np.allclose(b["hellinger_exact"], 2 * a["hellinger_exact"], equal_nan=True)
    first = curves_at(shipped_frame(), 0.0, "gaussian", 0.5, 6, 0.007)
    first["hellinger_exact"] = -1.0
    first.loc[first.index[0], "coverage_950"] = 9.0  # in place: the memoised arrays behind it (curve_arrays) stay
    first.iloc[:, first.columns.get_loc("method_valid")] = ~first["method_valid"].to_numpy()
    again = curves_at(shipped_frame(), 0.0, "gaussian", 0.5, 6, 0.007)
    assert np.allclose(again["hellinger_exact"], a["hellinger_exact"], equal_nan=True)
    assert again["coverage_950"].iloc[0] == a["coverage_950"].iloc[0]
    assert again["method_valid"].equals(a["method_valid"])
