"""stereo_uq: how well do linearisation and the unscented transform describe a
stereo-triangulated point? Monte Carlo ground truth, vectorised propagators,
and the metrics that compare them.

Modules: :mod:`~stereo_uq.camera`, :mod:`~stereo_uq.stereo`, :mod:`~stereo_uq.cholesky`,
:mod:`~stereo_uq.twoview`, :mod:`~stereo_uq.models`, :mod:`~stereo_uq.numdiff`,
:mod:`~stereo_uq.propagate`, :mod:`~stereo_uq.montecarlo` (with :mod:`~stereo_uq.blockstats`),
:mod:`~stereo_uq.methods`,
:mod:`~stereo_uq.metrics`, :mod:`~stereo_uq.scenes`, :mod:`~stereo_uq.io`.
"""

from . import camera, io, metrics, models, montecarlo, numdiff, propagate, scenes, stereo, twoview
from .camera import PinholeCamera
from .checks import check_covariance
from .montecarlo import MonteCarloMoments, moments
from .perf import tune_allocator
from .propagate import PROPAGATORS, cubature, gauss_hermite, linearised, second_order, unscented
from .stereo import RectifiedStereo
from .twoview import TwoViewRig, rectify
from .calibration import read_calibration
from .uncertainty import TriangulationResult, triangulate_with_uncertainty

__version__ = "0.1.0"

__all__ = [
    "camera", "io", "metrics", "models", "montecarlo", "numdiff", "propagate", "scenes", "stereo", "twoview",
    "PinholeCamera", "RectifiedStereo", "TwoViewRig", "rectify", "check_covariance",
    "MonteCarloMoments", "moments", "PROPAGATORS", "tune_allocator",
    "linearised", "unscented", "second_order", "cubature", "gauss_hermite",
    "read_calibration", "triangulate_with_uncertainty", "TriangulationResult",
]
