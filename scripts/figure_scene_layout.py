"""Figure `scene_layout`: top view (X-Z) of every scenario's points and the rig.

Inputs: results/scenes/*.parquet. Outputs: report/figures/scene_layout.pdf/.png.
"""

import numpy as np
import matplotlib.pyplot as plt

from stereo_uq import io, plotting


def main(scene_paths, pdf, png, image_width_px):
    plotting.use_style()
    scenes = io.load_tables(scene_paths, "scene")
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    markers = "osD^vP*X"
    for k, (name, g) in enumerate(scenes.groupby("scenario", sort=False)):
        ax.plot(g["x_true_m"], g["z_true_m"], markers[k % len(markers)], ms=4, label=f"{name} ({g['sweep'].iloc[0]})", alpha=0.85)
    f, b, cx = scenes["focal_px"].iloc[0], scenes["baseline_m"].iloc[0], scenes["cx_px"].iloc[0]
    zmax = scenes["z_true_m"].max() * 1.05
    z = np.linspace(0.0, zmax, 400)  # sampled: straight edges are curves on the symlog axis
    for c in (0.0, b):  # field-of-view edges of both cameras
        for u in (0.0, image_width_px):
            ax.plot(c + (u - cx) / f * z, z, color="0.6", lw=0.6, ls="--")
    ax.plot([0, b], [0, 0], "k^", ms=6, label="cameras (left, right)")
    ax.set_yscale("symlog", linthresh=5)
    ax.set_xlabel("lateral position X [m]")
    ax.set_ylabel("depth Z [m]")
    ax.set_ylim(0, zmax)
    xr = 1.4 * np.abs(scenes["x_true_m"]).max() + 2.0
    ax.set_xlim(-xr, xr)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7)
    ax.set_title(f"Scene layout (rig f = {f:.1f} px, b = {b:.3f} m; fields of view dashed)")
    plotting.save_figure(fig, pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.scenes), snakemake.output.pdf, snakemake.output.png, snakemake.params.image_width_px)
