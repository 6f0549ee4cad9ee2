"""A monotone cubic (PCHIP) through a few points and Brent's root finder: scipy's results without its imports.

The trust thresholds interpolate each crossing with ``scipy.interpolate.PchipInterpolator`` and solve it
with ``scipy.optimize.brentq``; importing the two costs about 0.9 s, most of ``advise --verify``'s time
after its sweep (issue 29). These are the same algorithms in the same floating-point order, so that every
threshold is the same to the last bit (``tests/core/test_interp.py`` compares them with ``==``):

- :func:`pchip`: Fritsch & Carlson (1980) derivatives (weighted harmonic means, zero at a change of sign)
  with the one-sided three-point end derivatives of Moler, *Numerical Computing with MATLAB*, sec. 3.6, as
  ``PchipInterpolator._find_derivatives``; the cubic Hermite coefficients and their evaluation in powers of
  ``x - x_i``, as ``CubicHermiteSpline`` and ``PPoly`` (extrapolating from the end intervals).
- :func:`brentq`: Brent (1973), ch. 4, as scipy's ``brentq.c`` (inverse quadratic or secant steps,
  bisection where they fall short), with scipy's default relative tolerance.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

__all__ = ["pchip", "brentq", "BRENTQ_RTOL"]

#: scipy.optimize.brentq's default relative tolerance, 4 machine epsilons.
BRENTQ_RTOL = 4 * float(np.finfo(float).eps)


def _end_derivative(h0, h1, m0, m1):
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)  # one-sided three-point estimate
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > 3.0 * abs(m0):
        return 3.0 * m0
    return d


def _derivatives(x, y):
    h = x[1:] - x[:-1]
    m = (y[1:] - y[:-1]) / h
    if y.size == 2:
        return np.array([m[0], m[0]])
    sm = np.sign(m)
    flat = (sm[1:] != sm[:-1]) | (m[1:] == 0) | (m[:-1] == 0)
    w1, w2 = 2 * h[1:] + h[:-1], h[1:] + 2 * h[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        whmean = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
    d = np.zeros_like(y)
    d[1:-1][~flat] = 1.0 / whmean[~flat]
    d[0] = _end_derivative(h[0], h[1], m[0], m[1])
    d[-1] = _end_derivative(h[-1], h[-2], m[-1], m[-2])
    return d


def pchip(x, y):
    """The PCHIP interpolant through ``(x, y)`` (``x`` strictly increasing, at least 2 points), as a function
    of one float."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape or x.size < 2 or not np.all(np.diff(x) > 0):
        raise ValueError("pchip needs at least 2 points with strictly increasing x")
    d = _derivatives(x, y)
    dx = np.diff(x)
    slope = np.diff(y) / dx
    t = (d[:-1] + d[1:] - 2 * slope) / dx
    c = np.stack((t / dx, (slope - d[:-1]) / dx - t, d[:-1], y[:-1]))
    knots, coef, last = x.tolist(), c.T.tolist(), x.size - 2

    def p(v: float) -> float:
        v = float(v)
        if math.isnan(v):
            return math.nan
        i = 0 if v < knots[0] else min(bisect.bisect_right(knots, v) - 1, last)  # np.searchsorted's side="right"
        s = v - knots[i]
        c0, c1, c2, c3 = coef[i]
        res, z = 0.0 + c3, s  # PPoly's order: lowest power first, z = s**k built by products
        res = res + c2 * z
        z *= s
        res = res + c1 * z
        z *= s
        return res + c0 * z

    return p


def brentq(f, a: float, b: float, xtol: float = 2e-12, rtol: float = BRENTQ_RTOL, maxiter: int = 100) -> float:
    """A root of ``f`` in ``[a, b]``, where ``f(a)`` and ``f(b)`` differ in sign."""
    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = f(xpre), f(xcur)
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError("f(a) and f(b) must have different signs")
    for _ in range(maxiter):
        if fpre != 0 and fcur != 0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)  # interpolate
            else:
                dpre = (fpre - fcur) / (xpre - xcur)  # extrapolate
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
                spre, scur = scur, stry  # a good short step
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = f(xcur)
    raise RuntimeError(f"brentq did not converge in {maxiter} iterations")
