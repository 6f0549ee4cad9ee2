"""Shared test data: the KITTI rig and random points in front of it (imported by tests at any depth)."""

import hashlib
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

ROOT = Path(__file__).resolve().parents[1]

KITTI = dict(focal_px=718.856, baseline_m=0.5372, cx=607.1928, cy=185.2157)


def random_points(rng, n, zmin=2.0, zmax=60.0):
    Z = rng.uniform(zmin, zmax, n)
    X = rng.uniform(-0.3, 0.3, n) * Z
    Y = rng.uniform(-0.1, 0.1, n) * Z
    return np.column_stack([X, Y, Z])


#: the calibration file of KITTI odometry sequence 00 (calib.txt), verbatim
KITTI_00 = """P0: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 0.000000000000e+00 0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00
P1: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.861448000000e+02 0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00
P2: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 4.538225000000e+01 0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 -1.130887000000e-01 0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 3.779761000000e-03
P3: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.372877000000e+02 0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 2.369057000000e+00 0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 4.915215000000e-03
Tr: 4.276802385584e-04 -9.999672484946e-01 -8.084491683471e-03 -1.198459927713e-02 -7.210626507497e-03 8.081198471645e-03 -9.999413164504e-01 -5.403984729748e-02 9.999738645903e-01 4.859485810390e-04 -7.206933692422e-03 -2.921968648686e-01
"""


PROBE = "dae17f6ef5d2a829"  # this digest of a BLAS gemv and dot with one thread: the kernel the digests hold for


def digest(*arrays):
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def _probe():
    with threadpool_limits(1):
        x = np.random.default_rng(0).standard_normal((3, 32768))
        return hashlib.sha256((x @ np.ones(32768)).tobytes() + np.dot(x[0], x[1]).tobytes()).hexdigest()[:16]
