"""Keys of floats made on different machines: matched by index within a tolerance, never by equality."""

import numpy as np
import pytest

from stereo_uq.core.grid import GRID_RTOL, grid_index, same_grid


def test_a_grid_one_ulp_off_matches_by_index_where_equality_fails():
    grid = np.geomspace(80.0, 3.0, 68)
    other = np.nextafter(grid, np.inf)  # another machine's geomspace: the last bit differs
    assert not np.isin(other, grid).any()  # what exact membership made of it
    np.testing.assert_array_equal(grid_index(other, grid), np.arange(grid.size))
    np.testing.assert_array_equal(grid_index(other[::-2], grid), np.arange(grid.size)[::-2])
    assert same_grid(grid, other) and not same_grid(grid, other[:-1])


def test_a_value_off_the_grid_is_named_and_a_grid_finer_than_the_tolerance_refused():
    grid = np.array([1.0, 2.0, 4.0])
    with pytest.raises(ValueError, match=r"d/sigma_d 3\.0 lies on no point of the grid"):
        grid_index([2.0, 3.0], grid, what="d/sigma_d")
    with pytest.raises(ValueError, match="closer than the matching tolerance"):
        grid_index([1.0], [1.0, 1.0 + GRID_RTOL / 10])
    assert grid_index([4.0 * (1 + GRID_RTOL / 2)], grid).tolist() == [2]
    assert not same_grid([1.0], [1.0 + 10 * GRID_RTOL])
