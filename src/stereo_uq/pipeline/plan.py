"""The config plan: every per-scenario setting resolved once, for the Snakefile, the config check, the
setup table, the scripts and the tests.

A scenario's samples, noise model, calibration sigmas, estimator and Monte Carlo settings are the shared
config sections (``montecarlo``, ``noise``, ``noise.calibration``) overlaid with the scenario's own keys;
the scenario groups (:func:`scenario_groups`) say which scenarios each figure, table and threshold reads.
Nothing here runs an experiment: these are pure functions of the config dict.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stereo_uq.geometry.noise import noise_model
from stereo_uq.groundtruth import variance_reduction as vr
from stereo_uq.groundtruth.settings import MonteCarloSettings
from stereo_uq.pipeline.store import read_table
from stereo_uq.geometry.estimand import sigma_px_of
from stereo_uq.realdata.selection import accepted_errors, recommended

__all__ = ["canonical", "scenario_samples", "scenario_noise", "scenario_calibration", "calibrated_scenario",
           "effective_estimator", "scenario_estimator", "mc_settings", "coverage_samples", "fused_diagnostics",
           "ScenarioGroups",
           "scenario_groups", "curve_ratios", "curve_sets", "load_empirical_errors", "monte_carlo_settings",
           "scene_noise", "matcher_sigma_px", "NOISE_KEYS"]

#: The keys of a scenario's noise model (config ``noise``, overlaid by ``scenarios.NAME.noise_model``).
NOISE_KEYS = ("model", "dof", "outlier_fraction", "outlier_scale", "empirical_scale")


def canonical(obj):
    """Dicts with recursively sorted keys: Snakemake compares params by repr, so the key order
    of a YAML file must not look like a change."""
    if isinstance(obj, dict):
        return {k: canonical(obj[k]) for k in sorted(obj)}
    if isinstance(obj, list):
        return [canonical(v) for v in obj]
    return obj


def scenario_samples(config: dict, name: str) -> int:
    """The scenario's Monte Carlo samples per point: ``scenarios.NAME.samples``, else ``montecarlo.samples``."""
    return config["scenarios"][name].get("samples", config["montecarlo"]["samples"])


def scenario_noise(config: dict, name: str) -> dict:
    """The scenario's pixel noise model: ``noise.*`` overlaid with ``scenarios.NAME.noise_model``."""
    merged = {k: config["noise"][k] for k in NOISE_KEYS}
    merged.update(config["scenarios"][name].get("noise_model", {}))
    return canonical(merged)


def scenario_calibration(config: dict, name: str) -> dict:
    """A scenario's calibration sigmas: the config's ``noise.calibration`` overlaid with
    ``scenarios.NAME.calibration`` (the keys given; the rest are 0 by :class:`CalibrationSigmas`)."""
    return {**config.get("noise", {}).get("calibration", {}), **config["scenarios"][name].get("calibration", {})}


def calibrated_scenario(config: dict, name: str) -> bool:
    """Whether the scenario's Monte Carlo draws the rig's parameters too (any non-zero calibration sigma)."""
    return any(v > 0 for v in scenario_calibration(config, name).values())


def effective_estimator(estimator: str, geometry: str, noise_model: str = "gaussian", calibration: bool = False) -> str:
    """The estimator a scenario runs with: ``control_variate`` needs the closed-form ``P(d > d_min)`` of a
    rectified rig and the moments of Gaussian pixel noise (:mod:`stereo_uq.groundtruth.variance_reduction`); other
    geometries, noise models and scenarios with calibration uncertainty use ``plain``."""
    if estimator not in vr.ESTIMATORS:
        raise ValueError(f"montecarlo.estimator must be one of {vr.ESTIMATORS}, got {estimator!r}")
    return estimator if geometry == "rectified" and noise_model == "gaussian" and not calibration else "plain"


def scenario_estimator(config: dict, name: str) -> str:
    """``montecarlo.estimator`` where it applies (rectified Gaussian scenarios without calibration), plain elsewhere."""
    return effective_estimator(config["montecarlo"]["estimator"], config["scenarios"][name]["geometry"],
                               scenario_noise(config, name)["model"], calibrated_scenario(config, name))


def mc_settings(config: dict, name: str, drop=()) -> dict:
    """The scenario's Monte Carlo settings (:class:`~stereo_uq.groundtruth.settings.MonteCarloSettings`) as a
    canonical dict, without the fields in ``drop``."""
    values = {
        "seed": config["seed"],
        "samples": scenario_samples(config, name),
        "block_size": config["montecarlo"]["block_size"],
        "groups": config["montecarlo"]["groups"],
        "d_min_px": config["estimand"]["d_min_px"],
        "estimator": scenario_estimator(config, name),
        "noise": {k: v for k, v in scenario_noise(config, name).items() if k != "empirical_scale"},
        "calibration": canonical(scenario_calibration(config, name)),
    }
    unknown = set(drop) - set(values)
    if unknown:
        raise ValueError(f"mc_settings: no such field(s) to drop: {sorted(unknown)}")
    return canonical({k: v for k, v in values.items() if k not in drop})


def coverage_samples(config: dict, name: str) -> int:
    """Coverage and quantiles use the run's first blocks: ``metrics.coverage_samples``, at most the scenario's
    samples."""
    return min(config["metrics"]["coverage_samples"], scenario_samples(config, name))


def fused_diagnostics(config: dict, name: str) -> bool:
    """Whether the scenario's metrics job draws its Monte Carlo blocks itself: with the plain estimator the
    diagnostics judge the run's own first blocks, and where those are all of its blocks (``coverage_samples``
    >= the scenario's samples, as for the slow geometries and the noise-model sweeps) drawing them in the
    shards too would triangulate every sample twice. The shards then draw none; the results are the same bits."""
    bs = config["montecarlo"]["block_size"]
    n_blocks = -(-scenario_samples(config, name) // bs)
    return scenario_estimator(config, name) == "plain" and -(-coverage_samples(config, name) // bs) >= n_blocks


@dataclass(frozen=True)
class ScenarioGroups:
    """Which scenarios each figure, table and threshold reads (lists keep the config's order).

    ``depth``: depth sweeps; ``calibrated_depth``: those that draw calibration uncertainty (the ensemble
    view); ``noise_depth``: rectified depth sweeps without it, under every noise model; ``rectified_depth``:
    those with Gaussian noise (the regime map's); ``rectified``: every rectified Gaussian scenario without
    calibration uncertainty; ``noise_models_swept``: the noise models of ``noise_depth``."""

    all: tuple
    depth: tuple
    calibrated_depth: tuple
    noise_depth: tuple
    rectified_depth: tuple
    rectified: tuple
    noise_models_swept: frozenset

    def with_sweep(self, config: dict, *sweeps) -> list:
        """The scenarios whose ``sweep`` is one of ``sweeps``."""
        return [s for s in self.all if config["scenarios"][s]["sweep"] in sweeps]


def scenario_groups(config: dict) -> ScenarioGroups:
    """The :class:`ScenarioGroups` of a (validated) config."""
    sc = config["scenarios"]
    names = tuple(sc)
    gaussian = {s for s in names if scenario_noise(config, s)["model"] == "gaussian"}
    calibrated = {s for s in names if calibrated_scenario(config, s)}
    depth = tuple(s for s in names if sc[s]["sweep"] == "depth_m")
    noise_depth = tuple(s for s in depth if sc[s]["geometry"] == "rectified" and s not in calibrated)
    return ScenarioGroups(
        all=names,
        depth=depth,
        calibrated_depth=tuple(s for s in depth if s in calibrated),
        noise_depth=noise_depth,
        rectified_depth=tuple(s for s in noise_depth if s in gaussian),
        rectified=tuple(s for s in names if sc[s]["geometry"] == "rectified" and s in gaussian and s not in calibrated),
        noise_models_swept=frozenset(scenario_noise(config, s)["model"] for s in noise_depth),
    )


def curve_ratios(regime_curves: dict) -> np.ndarray:
    """The d/sigma_d of the curves (config ``regime_curves``): log-spaced over the range, and denser in each
    dense range, largest first."""
    r = [np.geomspace(regime_curves["ratio_max"], regime_curves["ratio_min"], regime_curves["points"])]
    r += [np.geomspace(hi, lo, regime_curves["dense_points"] + 2)[1:-1] for lo, hi in regime_curves["dense"]]
    return np.unique(np.concatenate(r))[::-1]


def curve_sets(regime_curves: dict) -> list[dict]:
    """The curve sets the rule ``regime_curves`` measures (config ``regime_curves``): Gaussian noise at every
    ``corr_u`` of the grid, and each configured elliptical noise model at ``corr_u = 0``; each a dict with
    ``noise`` (the model's config section), ``corr_u``, ``key`` (``noise_model`` key, ``corr_u``) and
    ``stream`` (the seed's name: the Gaussian uncorrelated set keeps the historical ``regime_curves``). With
    ``calibration.input_dims``, one more set per yaw ratio ``f sigma_psi / sigma_d`` (0 and each of
    ``calibration.yaw_ratios``, Gaussian, ``corr_u = 0``) with ``yaw_ratio``, ``input_dims`` and ``samples``: the
    calibrated curves (:func:`stereo_uq.trust.curve_study.measure_curves`); with ``calibration.scale_ratios``, one more
    per scale ratio ``s = sqrt((sigma_f / f)^2 + (sigma_b / b)^2)`` and each of ``calibration.scale_yaw_ratios``, with
    ``scale_ratio`` too (the focal length drawn at ``sigma_f / f = s``), on the axis and at each of
    ``calibration.scale_axis_offsets`` (``axis_offset``: the points at ``a = (u_R - c_x) / f``); with
    ``calibration.cx_ratios``, every calibrated set again at each (``cx_ratio``: the principal point drawn at
    ``sigma_cx = cx_ratio sigma_d``); with ``"baseline"`` in ``calibration.scale_parameters``, the on-axis scale sets
    again drawing the baseline instead of the focal length (``scale_parameter``), and their cx twins; the later kinds
    listed after the earlier ones."""
    sets = []
    for c in regime_curves.get("corr_u", [0.0]):
        sets.append({"noise": {"model": "gaussian"}, "corr_u": float(c)})
    for spec in regime_curves.get("noise_models", []):
        sets.append({"noise": dict(spec), "corr_u": 0.0})
    cal = regime_curves.get("calibration", {})
    for q in ([0.0] + list(cal.get("yaw_ratios", []))) if cal.get("input_dims") else []:
        sets.append({"noise": {"model": "gaussian"}, "corr_u": 0.0, "yaw_ratio": float(q),
                     "input_dims": [int(n) for n in cal["input_dims"]], "samples": int(cal["samples"])})
    for a in [0.0] + list(cal.get("scale_axis_offsets", [])):
        for s in cal.get("scale_ratios", []) if cal.get("input_dims") else []:
            for q in cal.get("scale_yaw_ratios", [0.0]):
                sets.append({"noise": {"model": "gaussian"}, "corr_u": 0.0, "yaw_ratio": float(q),
                             "scale_ratio": float(s), "input_dims": [int(n) for n in cal["input_dims"]],
                             "samples": int(cal["samples"]), **({"axis_offset": float(a)} if a else {})})
    # appended in the order they were introduced, so that every earlier set keeps its index (its part): the cx twins
    # of the sets above, the scale sets that draw the baseline (on the axis: its error moves the point along its ray,
    # the same off it), and their cx twins
    twins = lambda group: [dict(st, cx_ratio=float(c)) for c in cal.get("cx_ratios", []) for st in group]  # noqa: E731
    calibrated = [st for st in sets if "input_dims" in st]
    baseline = [dict(st, scale_parameter="baseline") for st in calibrated if "scale_ratio" in st and "axis_offset" not in st
                and "baseline" in cal.get("scale_parameters", ["focal"])]
    sets += twins(calibrated) + baseline + twins(baseline)
    keys = set()
    for st in sets:
        st["key"] = f"{noise_model(st['noise']).key}|corr_u={st['corr_u']:g}" + (
            f"|yaw_ratio={st['yaw_ratio']:g}" if "input_dims" in st else "") + (
            f"|scale_ratio={st['scale_ratio']:g}" if "scale_ratio" in st else "") + (
            f"|axis_offset={st['axis_offset']:g}" if "axis_offset" in st else "") + (
            f"|cx_ratio={st['cx_ratio']:g}" if "cx_ratio" in st else "") + (
            "|baseline" if st.get("scale_parameter") == "baseline" else "")
        if st["key"] in keys:
            raise ValueError(f"regime_curves: the curve set {st['key']} is listed twice")
        keys.add(st["key"])
        st["stream"] = "regime_curves" if st["key"] == "gaussian|corr_u=0" else f"regime_curves/{st['key']}"
    return sets


def load_empirical_errors(matches_path, scale: int) -> np.ndarray:
    """The accepted matches' disparity errors at ``scale`` from a ``realdata_matches`` table file."""

    matches, _ = read_table(matches_path, "realdata_matches")
    return accepted_errors(matches, scale)


def scene_noise(spec: dict | None, errors_path=None, empirical_scale: int = 1):
    """The :class:`~stereo_uq.geometry.noise.NoiseModel` of a config noise section (``noise`` or a scenario's); an
    empirical model's errors are read from ``errors_path`` (the real matches) at ``empirical_scale``."""
    spec = dict(spec or {})
    errors = None
    if spec.get("model") == "empirical":
        if errors_path is None:
            raise ValueError("the empirical noise model needs the real matches (results/realdata/matches.parquet)")
        errors = load_empirical_errors(errors_path, empirical_scale)
    return noise_model(spec, errors)


def monte_carlo_settings(mc: dict, errors_path=None, empirical_scale: int = 1):
    """:class:`~stereo_uq.groundtruth.settings.MonteCarloSettings` from a rule's ``params.mc``; an empirical noise
    model's errors are read from ``errors_path`` (the real matches) at ``empirical_scale``."""
    values = dict(mc)
    if "noise" in values:
        values["noise"] = scene_noise(values["noise"], errors_path, empirical_scale)
    return MonteCarloSettings.from_dict(values)


def matcher_sigma_px(default_px: float, screening_path=None) -> float:
    """A sub-pixel matcher's pixel sigma: where the real-data rules ran (``screening_path``, table
    ``realdata_screening``), the recommended one that ``noise`` prints and ``advise --sigma-from`` takes (the
    screened sigma of the dense matches at the finest scale, over sqrt(2): matches near depth edges dropped),
    else ``default_px`` (config ``calibration_study.matcher_sigma_px``)."""
    if not screening_path:
        return float(default_px)

    try:
        return float(sigma_px_of(recommended(read_table(screening_path, "realdata_screening")[0])["sigma_d_px"]))
    except ValueError as exc:
        raise ValueError(f"{screening_path}: {exc}") from None
