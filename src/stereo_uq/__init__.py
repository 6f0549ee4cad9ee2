"""stereo_uq: how well do linearisation and the unscented transform describe a stereo-triangulated
point? Monte Carlo ground truth, vectorised propagators, and the metrics that compare them.

The subpackages are the layers, lowest first; a layer imports only from the layers below it, and the
siblings joined by ``|`` not from each other (the import-linter contract in ``pyproject.toml``, checked
by ``lint-imports`` in CI; ``docs/architecture.md`` lists every module):

``core`` < ``geometry`` < ``propagation`` < ``groundtruth`` < ``evaluation`` < ``realdata | calibration``
< ``pipeline`` < ``trust | report`` < ``cli`` < :mod:`stereo_uq.uncertainty`.

The public names below are loaded lazily (``lazy_loader``, with the ``__init__.pyi`` stub beside this
file), so ``import stereo_uq`` stays cheap: numpy, scipy and pandas load with the first name used.
"""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach_stub(__name__, __file__)

#: The version, single-sourced here (pyproject.toml reads it); provenance adds a hash of the source beside it.
__version__ = "0.1.0"
