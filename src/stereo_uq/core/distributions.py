"""The few scipy.stats formulas the pipeline needs, through scipy.special: the same numbers, bit for bit.

Importing ``scipy.stats`` costs about 1 s, which every metrics, sweep and real-data job and ``advise
--verify`` paid for a handful of normal and chi-square quantiles (issue 29). scipy.special (about 0.3 s)
holds the functions scipy.stats itself evaluates; each function here is the expression scipy.stats
computes for the standard case (``loc`` 0 and ``scale`` 1 unless given), so that results do not move in
the last bit (``tests/core/test_distributions.py`` compares them with ``==``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["norm_pdf", "norm_cdf", "norm_sf", "norm_ppf", "chi2_ppf", "t_cdf", "binom_ppf"]

_NORM_PDF_C = np.sqrt(2 * np.pi)


def norm_pdf(x, loc=0.0, scale=1.0):
    """``scipy.stats.norm.pdf(x, loc, scale)`` for finite ``scale > 0``."""
    z = (np.asarray(x, dtype=float) - loc) / scale
    return np.exp(-(z**2) / 2.0) / _NORM_PDF_C / scale


def norm_cdf(x):
    """``scipy.stats.norm.cdf(x)``."""
    from scipy.special import ndtr

    return ndtr(np.asarray(x, dtype=float))


def norm_sf(x, loc=0.0, scale=1.0):
    """``scipy.stats.norm.sf(x, loc, scale)`` for finite ``scale > 0``."""
    from scipy.special import ndtr

    return ndtr(-((np.asarray(x, dtype=float) - loc) / scale))


def norm_ppf(q):
    """``scipy.stats.norm.ppf(q)`` for ``0 < q < 1``."""
    from scipy.special import ndtri

    return ndtri(np.asarray(q, dtype=float))


def chi2_ppf(q, dof):
    """``scipy.stats.chi2.ppf(q, dof)`` for ``0 < q < 1``: ``2 gammaincinv(dof / 2, q)``."""
    from scipy.special import gammaincinv

    return 2 * gammaincinv(np.asarray(dof, dtype=float) / 2, np.asarray(q, dtype=float))


def t_cdf(x, dof):
    """``scipy.stats.t.cdf(x, dof)``."""
    from scipy.special import stdtr

    return stdtr(np.asarray(dof, dtype=float), np.asarray(x, dtype=float))


def binom_ppf(q, n, p):
    """``scipy.stats.binom.ppf(q, n, p)`` for ``0 < q < 1``: the smallest count ``k`` with
    ``P(K <= k) >= q``, from the continuous inverse ``bdtrik`` rounded up and checked one below."""
    from scipy.special import bdtr, bdtrik

    q, p = np.asarray(q, dtype=float), np.asarray(p, dtype=float)
    n = np.asarray(n, dtype=np.int64)  # bdtr takes an integer count
    vals = np.ceil(bdtrik(q, n.astype(float), p))
    below = np.maximum(vals - 1, 0)
    out = np.where(bdtr(below, n, p) >= q, below, vals)
    return out[()] if out.ndim == 0 else out
