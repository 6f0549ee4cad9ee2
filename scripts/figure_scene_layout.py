"""Figure `scene_layout`: top view (X-Z) of every scenario's points and the rig.

Inputs: results/scenes/*.parquet. Outputs: report/figures/scene_layout.pdf/.png.
"""

import numpy as np

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting


def main(scene_paths, pdf, png, image_width_px, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    scenes = io.load_tables(scene_paths, "scene")
    fig, ax = plotting.subplots(1, 1, aspect=0.5)
    markers = "osD^vP*X"
    for k, (name, g) in enumerate(scenes.groupby("scenario", sort=False)):
        ax.plot(g["x_true_m"], g["z_true_m"], markers[k % len(markers)], ms=4, label=f"{name} ({g['sweep'].iloc[0]})",
                alpha=0.85)
    f, b, cx = scenes["focal_px"].iloc[0], scenes["baseline_m"].iloc[0], scenes["cx_px"].iloc[0]
    zmax = scenes["z_true_m"].max() * 1.3
    zmin = scenes["z_true_m"].min() / 1.5
    z = np.geomspace(zmin, zmax, 400)  # sampled: straight edges are smooth curves on the log axis
    for c in (0.0, b):  # field-of-view edges of both cameras
        for u in (0.0, image_width_px):
            ax.plot(c + (u - cx) / f * z, z, color="0.6", lw=0.6, ls="--")
    ax.set_yscale("log")
    ax.set_xlabel("lateral position X [m]")
    ax.set_ylabel("depth Z [m]")
    ax.set_ylim(zmin, zmax)
    xr = 1.4 * np.abs(scenes["x_true_m"]).max() + 2.0
    ax.set_xlim(-xr, xr)
    ax.plot([], [], color="0.6", lw=0.6, ls="--", label="fields of view")
    fig.legend(loc="outside right center")
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.scenes), snakemake.output.pdf, snakemake.output.png, snakemake.params.image_width_px,
         page=snakemake.params.page,
         log_path=snakemake.log[0])
