"""Figure `realdata_matches`: the left image of the real pair with its accepted matches coloured by the
absolute disparity error (log scale), rejected candidates as grey crosses (scale 1/1 of the run).

Input: results/realdata/matches.parquet (and the pair itself, realdata.dataset). Outputs:
report/figures/realdata_matches.pdf/.png.
"""

import numpy as np
from matplotlib.colors import LogNorm

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.realdata.datasets import downscale, load_pair
from stereo_uq.report import plotting


def main(matches_path, pdf, png, dataset, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    m, _ = io.read_table(matches_path, "realdata_matches")
    s = int(m["scale"].min())
    m = m[m["scale"] == s]
    pair = downscale(load_pair(dataset), s)
    H, W = pair.left.shape
    fig, ax = plotting.subplots(1, 1, aspect=H / W * 0.85)
    ax.imshow(pair.left, cmap="gray", vmin=0, vmax=255, rasterized=True)
    rej = m[~m["accepted"]]
    ax.plot(rej["x_px"], rej["y_px"], "x", ms=2.5, color="0.75", mew=0.6, label="rejected")
    acc = m[m["accepted"]]
    err = np.clip(acc["error_px"].abs().to_numpy(), 0.01, 10)
    sc = ax.scatter(acc["x_px"], acc["y_px"], c=err, s=6, cmap="plasma", norm=LogNorm(0.01, 10), linewidths=0)
    cb = fig.colorbar(sc, ax=ax, shrink=0.9)
    cb.set_label("|disparity error| [px]")
    ax.set_axis_off()
    ax.set_title(f"{pair.name}, scale 1/{s}: {len(acc)} accepted, {len(rej)} rejected", fontsize="small")
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(snakemake.input.matches, snakemake.output.pdf, snakemake.output.png, snakemake.params.dataset,
         page=snakemake.params.page, log_path=snakemake.log[0])
