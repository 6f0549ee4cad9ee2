"""Matching floats that were computed on different machines: by index into a grid, within a tolerance.

Layer: core. ``np.geomspace`` (and every libm call behind a grid) may round differently in the last bit
from one machine, or one build of numpy, to another; the shipped curves were computed on one machine and are
read on every other. So no lookup, join or membership test of this project compares such floats for
equality: a value is keyed by the *index* of the grid point it lies within a relative tolerance of
(:func:`grid_index`), and grids are compared with :func:`same_grid`. The tolerance (:data:`GRID_RTOL`, 1e-9)
is far above the few ulps (~1e-16 relative) machines differ by, and far below the spacing of any grid the
project builds (the curves' d / sigma_d grid steps by more than 1 %).
"""
from __future__ import annotations

import numpy as np

__all__ = ["GRID_RTOL", "grid_index", "same_grid"]

#: Relative tolerance within which two grid values are the same point.
GRID_RTOL = 1e-9


def grid_index(values, grid, rtol: float = GRID_RTOL, what: str = "value") -> np.ndarray:
    """Index into ``grid`` of each entry of ``values``: the grid point it lies within ``rtol`` (relative) of.

    Parameters
    ----------
    values : array_like, shape (M,)
        The values to key (e.g. d / sigma_d computed on this machine).
    grid : array_like, shape (K,)
        The grid they should lie on (e.g. the shipped curves' d / sigma_d), in any order.
    rtol : float
        Relative tolerance; must be smaller than half the grid's smallest relative spacing.
    what : str
        What the values are, for the error message.

    Returns
    -------
    ndarray of int64, shape (M,)
        ``grid[idx]`` is the grid point of each value.

    Raises
    ------
    ValueError
        Naming the first value that lies within ``rtol`` of no grid point, or a grid whose points are closer
        than the tolerance (so that a value could match two).
    """
    v = np.atleast_1d(np.asarray(values, dtype=float))
    g = np.atleast_1d(np.asarray(grid, dtype=float))
    if g.size == 0:
        raise ValueError(f"no grid to match the {what}s against")
    order = np.argsort(g, kind="stable")
    gs = g[order]
    if gs.size > 1 and np.any(np.diff(gs) <= rtol * np.maximum(np.abs(gs[1:]), np.abs(gs[:-1]))):
        raise ValueError(f"the grid of {what}s has points closer than the matching tolerance {rtol:g}")
    j = np.clip(np.searchsorted(gs, v), 1, max(gs.size - 1, 1))
    lo = np.clip(j - 1, 0, gs.size - 1)
    hi = np.clip(j, 0, gs.size - 1)
    pick = np.where(np.abs(gs[hi] - v) < np.abs(gs[lo] - v), hi, lo)
    bad = ~(np.abs(gs[pick] - v) <= rtol * np.maximum(np.abs(v), np.abs(gs[pick])))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{what} {float(v[k])!r} lies on no point of the grid [{gs[0]:g} .. {gs[-1]:g}] "
                         f"(relative tolerance {rtol:g}; nearest {float(gs[pick[k]])!r})")
    return order[pick].astype(np.int64)


def same_grid(a, b, rtol: float = GRID_RTOL) -> bool:
    """Whether two grids have the same points in the same order, each within ``rtol`` (relative)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= rtol * np.maximum(np.abs(a), np.abs(b))))
