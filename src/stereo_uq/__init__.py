"""stereo_uq: how well do linearisation and the unscented transform describe a
stereo-triangulated point? Monte Carlo ground truth, vectorised propagators,
and the metrics that compare them.

Modules by layer. A module imports only from its own layer or the layers above it in
this list (lazy imports included); ``tests/test_architecture.py`` holds the same map and
fails when a module imports from a later layer, or when a module is missing from it.

1. core: :mod:`~stereo_uq.checks` (validators), :mod:`~stereo_uq.cholesky` (batched Cholesky),
   :mod:`~stereo_uq.numdiff` (finite differences), :mod:`~stereo_uq.perf` (threads, allocator).
2. geometry and noise: :mod:`~stereo_uq.camera`, :mod:`~stereo_uq.stereo` (the rectified rig),
   :mod:`~stereo_uq.twoview`, :mod:`~stereo_uq.models` (every geometry as one measurement model),
   :mod:`~stereo_uq.calibration` (calibration files), :mod:`~stereo_uq.noise` (pixel noise models),
   :mod:`~stereo_uq.estimand` (the declared estimand d > d_min), :mod:`~stereo_uq.density` (the exact
   density of a rectified point), :mod:`~stereo_uq.stereodata` (real pairs with ground truth),
   :mod:`~stereo_uq.matching` (a sparse stereo matcher).
3. propagation: :mod:`~stereo_uq.propagate` (linearisation, UT, ...), :mod:`~stereo_uq.methods`
   (the pipeline's methods on a measurement model), :mod:`~stereo_uq.calibration_uq` (calibration
   uncertainty, linearised).
4. ground truth: :mod:`~stereo_uq.blockstats`, :mod:`~stereo_uq.blocks` (the seeded block loop),
   :mod:`~stereo_uq.montecarlo` (moments),
   :mod:`~stereo_uq.variance_reduction`, :mod:`~stereo_uq.adaptive`, :mod:`~stereo_uq.reference`
   (quadrature), :mod:`~stereo_uq.settings` (one run's Monte Carlo settings).
5. evaluation: :mod:`~stereo_uq.metrics`, :mod:`~stereo_uq.diagnostics` (statistics of the samples),
   :mod:`~stereo_uq.regime` (trust thresholds), :mod:`~stereo_uq.realnoise` (real matching errors),
   :mod:`~stereo_uq.rigstudy` (one rig's systematic calibration error).
6. pipeline: :mod:`~stereo_uq.io` (tables), :mod:`~stereo_uq.frames` (statistics <-> tables),
   :mod:`~stereo_uq.scenes`, :mod:`~stereo_uq.assess` (the metrics stage), :mod:`~stereo_uq.pipeline`
   (the stages), :mod:`~stereo_uq.sweeps` (in-memory sweeps), :mod:`~stereo_uq.curves` (the shipped
   trust curves and their lookup), :mod:`~stereo_uq.configcheck`,
   :mod:`~stereo_uq.joblog`, :mod:`~stereo_uq.realdata` (the real-data stages).
7. reporting: :mod:`~stereo_uq.labels`, :mod:`~stereo_uq.numfmt`, :mod:`~stereo_uq.plotting`,
   :mod:`~stereo_uq.tables`, :mod:`~stereo_uq.setuptable`, :mod:`~stereo_uq.chapter`, :mod:`~stereo_uq.illustrate`,
   :mod:`~stereo_uq.realreport` (the real-data tables and paragraph).
8. apps: :mod:`~stereo_uq.advise` (``python -m stereo_uq``, :mod:`~stereo_uq.__main__`),
   :mod:`~stereo_uq.advisereport` (what advise prints), :mod:`~stereo_uq.noisecli` (``python -m stereo_uq noise``),
   :mod:`~stereo_uq.uncertainty` (:func:`triangulate_with_uncertainty`).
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
