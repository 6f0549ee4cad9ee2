"""core.interp: scipy's PchipInterpolator and brentq, to the last bit (the trust thresholds must not move
when they stop importing scipy.interpolate and scipy.optimize; issue 29), and the properties that define
them (through the points, monotone between them, a root within tolerance)."""

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq as scipy_brentq

from stereo_uq.core.interp import brentq, pchip


def _cases(n=400, seed=7):
    rng = np.random.default_rng(seed)
    for k in range(n):
        m = int(rng.integers(2, 7))
        x = np.cumsum(rng.uniform(0.05, 1.0, m)) + rng.normal()
        kind = k % 4
        if kind == 0:
            y = rng.normal(size=m)  # anything
        elif kind == 1:
            y = np.sort(rng.uniform(0.8, 0.96, m))  # a coverage curve rising with d/sigma_d
        elif kind == 2:
            y = np.log(np.sort(rng.uniform(0.01, 0.4, m))[::-1])  # a log divergence falling
        else:
            y = np.round(rng.normal(size=m), 1)  # ties and flat segments
        yield x, y


def test_pchip_equals_scipy_bit_for_bit_inside_at_the_knots_and_beyond():
    for x, y in _cases():
        ours, theirs = pchip(x, y), PchipInterpolator(x, y)
        t = np.concatenate([x, np.linspace(x[0] - 0.3, x[-1] + 0.3, 37), (x[1:] + x[:-1]) / 2])
        got = np.array([ours(v) for v in t])
        want = theirs(t)
        assert np.array_equal(got, want), np.max(np.abs(got - want))


def test_pchip_goes_through_the_points_and_keeps_each_interval_monotone():
    for x, y in _cases(100, seed=3):
        p = pchip(x, y)
        np.testing.assert_allclose([p(v) for v in x], y, rtol=0, atol=1e-12)
        for i in range(x.size - 1):
            v = np.array([p(t) for t in np.linspace(x[i], x[i + 1], 50)])
            lo, hi = min(y[i], y[i + 1]), max(y[i], y[i + 1])
            assert np.all(v >= lo - 1e-12) and np.all(v <= hi + 1e-12)


def test_brentq_equals_scipy_bit_for_bit_on_the_crossings():
    n = 0
    for x, y in _cases():
        p = pchip(x, y)
        limit = float(np.median(y)) + 1e-3
        g = lambda t: p(t) - limit  # noqa: E731
        for a, b in zip(x[:-1], x[1:]):
            if g(a) * g(b) < 0:
                assert brentq(g, a, b, xtol=1e-12) == scipy_brentq(g, a, b, xtol=1e-12)
                n += 1
    assert n > 100


@pytest.mark.parametrize("f,a,b,root", [(lambda t: t**3 - 2, 0.0, 3.0, 2 ** (1 / 3)), (np.cos, 0.0, 3.0, np.pi / 2),
                                         (lambda t: np.exp(t) - 10, -5.0, 5.0, np.log(10))])
def test_brentq_finds_known_roots_and_equals_scipy(f, a, b, root):
    g = lambda t: float(f(t))  # noqa: E731
    assert abs(brentq(g, a, b) - root) < 1e-11
    assert brentq(g, a, b) == scipy_brentq(g, a, b)
    with pytest.raises(ValueError, match="different signs"):
        brentq(g, a, a + 1e-3)
