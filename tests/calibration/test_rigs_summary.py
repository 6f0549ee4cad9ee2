"""The one-rig study's statistics carry their uncertainty (issue 28, item 6): a distribution-free interval
for every rig quantile, checked for its coverage against a known distribution, and the sentence prints it."""

import numpy as np
import pandas as pd
from scipy import stats

from stereo_uq.calibration.rigs import quantile_interval, rig_summary
from stereo_uq.report.chapter import rigs_sentence


def test_the_quantile_interval_covers_the_population_quantile_95_percent_of_the_time():
    rng = np.random.default_rng(5)
    for q in (0.05, 0.5, 0.95):
        truth = stats.halfnorm.ppf(q)
        hits = sum(lo <= truth <= hi for lo, hi in (quantile_interval(np.abs(rng.standard_normal(200)), q)
                                                     for _ in range(600)))
        # at least 95 % by construction (order statistics are conservative): 600 draws, 3 binomial s.e.
        assert 0.95 - 3 * np.sqrt(0.05 * 0.95 / 600) <= hits / 600 <= 1.0, (q, hits)


def _table(R=200, seed=2):
    rng = np.random.default_rng(seed)
    rows = []
    for z in (2.0, 80.0):
        e = rng.standard_normal(R)
        cov = np.clip(rng.normal(0.93, 0.1, R), 0, 1)
        for r in range(R):
            rows.append(dict(sigma_choice="matcher", sigma_px=0.156, rig=r, depth_m=z, d_over_sigma_d=100 / z,
                             systematic_error_m=0.01 * e[r], sigma_z_pixel_m=0.01, samples=1000, coverage_pixel=0.1,
                             coverage_ensemble=cov[r], interval_coverage_pixel=0.8, interval_coverage_ensemble=0.95,
                             coverage_level=0.95))
    return pd.DataFrame(rows)


def test_the_summary_and_the_sentence_give_every_rig_statistic_its_uncertainty():
    s = rig_summary(_table())
    r = s.iloc[0]
    assert r["abs_error_over_sigma_median_lo"] <= r["abs_error_over_sigma_median"] <= r["abs_error_over_sigma_median_hi"]
    np.testing.assert_allclose(r["coverage_ensemble_mean_se"], _table().query("depth_m == 2")["coverage_ensemble"]
                               .std(ddof=1) / np.sqrt(200), rtol=1e-12)
    text = rigs_sentence(s)
    assert f"{r['abs_error_over_sigma_median']:.2f}~[" in text and "brackets: 95~\\% intervals" in text
    assert "$0.9" in text and "(" in text.split("ensemble ellipsoid covers", 1)[1][:12]
