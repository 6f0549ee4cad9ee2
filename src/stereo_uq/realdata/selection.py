"""Rows of the real-data tables that other stages take: the accepted matches' errors (the empirical noise model
resamples them) and the recommended recipe of a screening table (``noise``, ``advise --sigma-from`` and the
calibration study take its sigma).

Layer: realdata. Pure table filters, apart from the matcher and the propagators, so that the Monte Carlo jobs
that read real errors run (and are hashed for reruns) without them.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["accepted_errors", "recommended"]


def accepted_errors(matches: pd.DataFrame, scale: int | None = None) -> np.ndarray:
    """The disparity errors (px) of the accepted matches (at one scale, or all)."""
    m = matches[matches["accepted"]]
    if scale is not None:
        if int(scale) not in set(m["scale"]):
            raise ValueError(f"no accepted matches at scale {scale}; scales: {sorted(set(matches['scale']))}")
        m = m[m["scale"] == int(scale)]
    return m["error_px"].to_numpy(dtype=float)


def recommended(screening: pd.DataFrame) -> pd.Series:
    """The recommended recipe of a ``realdata_screening`` table: the screened sigma of the dense matches at the
    finest scale (what ``noise`` prints, ``advise --sigma-from`` and the calibration study take)."""
    r = screening[(screening["matcher"] == "dense") & (screening["sigma_choice"] == "screened")]
    if r.empty:
        raise ValueError("the screening table has no screened sigma of the dense matches")
    return r.sort_values("scale").iloc[0]
