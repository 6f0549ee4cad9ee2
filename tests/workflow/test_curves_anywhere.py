"""Issue 37: the shipped curves were computed on one machine and are read on every other. A machine whose
np.geomspace differs in the last bit must run the rules that read them (here the rule scripts that take the
curves table as input: regime_invariance, whose calibrated rows join this machine's grid to the curves')."""

import importlib.util

import numpy as np
from workflow_helpers import ROOT

from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.plan import curve_ratios
from stereo_uq.trust.curves import shipped_curves


def _script(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_regime_invariance_runs_on_shipped_curves_whose_grid_is_one_ulp_off(tmp_path):
    df, prov = shipped_curves()
    settings = dict(prov["curves"])
    here = curve_ratios(settings)  # this machine's grid
    for direction in (np.inf, -np.inf):  # the curves' grid one ulp above, then below this machine's
        off = df.assign(d_over_sigma_d=np.nextafter(df["d_over_sigma_d"].to_numpy(), direction))
        assert np.isin(np.unique(off["d_over_sigma_d"]), here).mean() < 0.5  # exact membership fails for most
        curves_path, out = tmp_path / "curves.parquet", tmp_path / f"invariance{direction}.parquet"
        io.write_table(off, curves_path, "regime_curves", prov)
        _script("regime_invariance").main(curves_path, out, dict(settings, invariance_samples=2048),
                                          settings.get("seed", 20261213), settings["d_min_px"])
        inv, _ = io.read_table(out, "regime_invariance")
        calibrated = inv[inv["quantity"].isin(["sigma_cx/sigma_d", "calibration bounds, f sigma_yaw/sigma_d"])]
        assert not calibrated.empty  # the rows that joined the two grids
        assert np.isfinite(calibrated["shift_rel"]).any()
