"""The settings of one Monte Carlo run, as one frozen object.

Layer: ground truth. The seed, the samples per point, the block layout, the jackknife groups,
the declared estimand and the estimator decide every sample and every standard error: the
pipeline's stages (:mod:`stereo_uq.pipeline.stages`), the rule scripts and the provenance of their
tables all take them from one :class:`MonteCarloSettings`, built from the config by the
workflow (``workflow/rules/common.smk``: ``mc_settings``), validated once.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import numpy as np

from stereo_uq.geometry.estimand import DEFAULT_D_MIN_PX, check_d_min
from stereo_uq.geometry.noise import GAUSSIAN, NoiseModel, noise_model
from stereo_uq.groundtruth import montecarlo as mc
from stereo_uq.groundtruth.ensemble import ENSEMBLE_HELLINGER_SAMPLES
from stereo_uq.groundtruth.variance_reduction import ESTIMATORS
from stereo_uq.propagation.calibrated import NO_CALIBRATION, CalibrationSigmas

__all__ = ["MonteCarloSettings"]


@dataclass(frozen=True)
class MonteCarloSettings:
    """Everything that fixes a Monte Carlo run's samples and its jackknife.

    Attributes
    ----------
    seed : int
        Root seed (config ``seed``); a scenario's key is added by :func:`stereo_uq.groundtruth.seeding.scenario_seed`.
    samples : int
        Samples per point, accepted + rejected (``montecarlo.samples`` or the scenario's ``samples``).
    block_size : int
        Samples per seeded block (``montecarlo.block_size``).
    groups : int
        Jackknife groups of blocks (``montecarlo.groups``).
    d_min_px : float
        The declared estimand ``d > d_min_px`` (``estimand.d_min_px``).
    estimator : str
        ``plain`` or ``control_variate`` (the estimator the scenario runs with; the control variate
        needs Gaussian noise).
    noise : NoiseModel
        The pixel noise model the samples are drawn from (:class:`stereo_uq.geometry.noise.NoiseModel`).
    calibration : CalibrationSigmas
        Uncertainty of the rig's parameters (``noise.calibration``, :mod:`stereo_uq.propagation.calibrated`): where
        any sigma is non-zero, every sample draws a rig as well as pixels, in the same seeded blocks (the
        augmented input ``(pixels, theta)``); Gaussian pixel noise and the plain estimator only.
    ensemble_hellinger_samples : int
        With calibration uncertainty, the samples per point (whole blocks from the first) the Hellinger distance is
        judged on: the ensemble's density is an estimate dearer than the draw
        (:data:`~stereo_uq.groundtruth.ensemble.ENSEMBLE_HELLINGER_SAMPLES` by default; ``advise --verify`` and the
        calibrated curves take every sample).
    """

    seed: int
    samples: int
    block_size: int = mc.DEFAULT_BLOCK_SIZE
    groups: int = mc.DEFAULT_GROUPS
    d_min_px: float = DEFAULT_D_MIN_PX
    estimator: str = "plain"
    noise: NoiseModel = GAUSSIAN
    calibration: CalibrationSigmas = NO_CALIBRATION
    ensemble_hellinger_samples: int = ENSEMBLE_HELLINGER_SAMPLES

    def __post_init__(self):
        for name in ("seed", "samples", "block_size", "groups", "ensemble_hellinger_samples"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise ValueError(f"montecarlo settings: {name} must be an integer, got {v!r}")
            object.__setattr__(self, name, int(v))
        if self.seed < 0:
            raise ValueError(f"montecarlo settings: seed must be >= 0, got {self.seed}")
        mc.block_sizes(self.samples, self.block_size)  # samples >= 1, block_size >= 2
        if self.groups < 2:
            raise ValueError(f"montecarlo settings: groups must be >= 2, got {self.groups}")
        if self.ensemble_hellinger_samples < 2:
            raise ValueError(f"montecarlo settings: ensemble_hellinger_samples must be >= 2, got "
                             f"{self.ensemble_hellinger_samples}")
        object.__setattr__(self, "d_min_px", check_d_min(self.d_min_px))
        if self.estimator not in ESTIMATORS:
            raise ValueError(f"montecarlo settings: estimator must be one of {ESTIMATORS}, got {self.estimator!r}")
        if not isinstance(self.noise, NoiseModel):
            raise ValueError(f"montecarlo settings: noise must be a NoiseModel, got {type(self.noise).__name__}")
        if self.estimator == "control_variate" and not self.noise.is_gaussian:
            raise ValueError(f"montecarlo settings: the control variate needs Gaussian noise, got "
                             f"{self.noise.describe()}")
        try:
            object.__setattr__(self, "calibration", CalibrationSigmas.from_mapping(self.calibration))
        except ValueError as exc:
            raise ValueError(f"montecarlo settings: {exc}") from None
        if self.calibration.any and not self.noise.is_gaussian:
            raise ValueError(f"montecarlo settings: calibration uncertainty is drawn with Gaussian pixel noise only, "
                             f"got {self.noise.describe()}")
        if self.calibration.any and self.estimator != "plain":
            raise ValueError("montecarlo settings: calibration uncertainty needs the plain estimator (the control "
                             "variate's closed forms are the pixel-noise-only ones)")

    @classmethod
    def from_dict(cls, values: dict, errors_px=None) -> MonteCarloSettings:
        """From a mapping with the field names (a rule's ``params.mc``); ``noise`` is a NoiseModel or a config
        section (:func:`stereo_uq.geometry.noise.noise_model`), ``errors_px`` the measured errors of an empirical model.
        An unknown key is an error naming it."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"montecarlo settings: unknown key(s) {unknown}; known: {sorted(known)}")
        values = dict(values)
        if "noise" in values and not isinstance(values["noise"], NoiseModel):
            values["noise"] = noise_model(values["noise"], errors_px)
        return cls(**values)

    def as_dict(self) -> dict:
        """The fields as plain values (for provenance; the noise model as its description)."""
        d = asdict(self)
        d["noise"] = self.noise.describe()
        return d

    @property
    def n_blocks(self) -> int:
        return int(mc.block_sizes(self.samples, self.block_size).size)

    def shard_blocks(self, shards: int, shard: int) -> np.ndarray:
        """The blocks of shard ``shard`` of ``shards`` (:func:`stereo_uq.groundtruth.montecarlo.shard_blocks`)."""
        return mc.shard_blocks(self.samples, self.block_size, shards, shard)

    def first_blocks(self, max_samples: int) -> np.ndarray:
        """The run's first whole blocks holding at least ``max_samples`` samples (all blocks if fewer)."""
        return np.arange(min(self.n_blocks, -(-int(max_samples) // self.block_size)))

    def plan(self, mean, cov, key, point_ids=None, blocks=None) -> mc.BlockPlan:
        """The run's blocks of these points (:func:`stereo_uq.groundtruth.montecarlo.iter_blocks`); ``key`` is the
        scenario's seed tuple."""
        return mc.iter_blocks(mean, cov, self.samples, key, self.block_size, blocks=blocks, point_ids=point_ids,
                              noise=self.noise)
