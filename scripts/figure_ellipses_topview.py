"""Figure `ellipses_topview`: MC samples (X-Z) with each method's and MC's 95 % ellipses at several depths.

Inputs: the depth scene, its MC moments and propagated tables. The samples are
the run's own first block of each point (drawn by montecarlo.iter_blocks, as the run drew it). Outputs:
report/figures/ellipses_topview.pdf/.png.
"""

import numpy as np

from stereo_uq.core.distributions import chi2_ppf
from stereo_uq.core.joblog import setup_logging
from stereo_uq.groundtruth.montecarlo import iter_blocks
from stereo_uq.groundtruth.seeding import scenario_seed
from stereo_uq.pipeline import schemas
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.scenes import rig_groups, scene_inputs
from stereo_uq.report import plotting

N_SHOW = 4000


def main(scene_path, moments_path, propagated_paths, pdf, png, seed, samples, block_size, level, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    scene, _ = io.read_table(scene_path, "scene")
    mcm, _ = io.read_table(moments_path, "montecarlo")
    prop = io.load_tables(propagated_paths, "propagated")
    pids, mu, cov = scene_inputs(scene)
    # the points nearest to these d / sigma_d: near-linear, mild, strong and extreme non-linearity
    dsd = scene["d_over_sigma_d"].to_numpy()
    picks = np.unique([int(np.argmin(np.abs(np.log(dsd / t)))) for t in (100.0, 20.0, 8.0, 4.0)])
    r2 = chi2_ppf(level, 2)
    fig, axes = plotting.subplots(1, len(picks), aspect=0.55)
    axes = np.atleast_1d(axes)
    model = dict((int(i), m) for rows, m in rig_groups(scene) for i in rows)
    name = scene["scenario"].iloc[0]
    for ax, i in zip(axes, picks):
        (first,) = iter_blocks(mu[i:i + 1], cov[i:i + 1], samples, scenario_seed(seed, name), block_size, blocks=[0],
                               point_ids=pids[i:i + 1])
        x = first.samples().T
        y = model[int(i)].triangulate(x[:N_SHOW])
        y = y[np.isfinite(y).all(1)]
        ax.plot(y[:, 0], y[:, 2], ".", ms=1, color="0.6", alpha=0.5, rasterized=True)
        row = mcm[mcm["point_id"] == pids[i]]
        C = schemas.cov_from_columns(row, "cov")[0]
        m = row[schemas.vec_columns("mean")].to_numpy()[0]
        e = plotting.ellipse_points(m[[0, 2]], C[np.ix_([0, 2], [0, 2])], r2)
        ax.plot(e[:, 0], e[:, 1], color=plotting.MC_COLOUR, ls=":", lw=1.4, label="MC moments")
        for (meth, var), g in prop.groupby(["method", "variant"], sort=False):
            g = g[(g["point_id"] == pids[i]) & g["valid"]]
            if g.empty:
                continue
            Cm, mm = schemas.cov_from_columns(g, "cov")[0], g[schemas.vec_columns("mean")].to_numpy()[0]
            e = plotting.ellipse_points(mm[[0, 2]], Cm[np.ix_([0, 2], [0, 2])], r2, n=400)
            if g["representation"].iloc[0] == "inverse_depth":  # (X/Z, 1/Z) region mapped to (X, Z)
                e = e[e[:, 1] > 0]
                e = np.column_stack([e[:, 0] / e[:, 1], 1 / e[:, 1]])
            ax.plot(e[:, 0], e[:, 1], color=plotting.method_colour(meth), ls=plotting.method_linestyle(meth),
                    label=plotting.short_label(meth, var))
        ax.plot(scene["x_true_m"].iloc[i], scene["z_true_m"].iloc[i], "k+", ms=8, label="true point")
        ax.set_title(f"$Z$ = {scene['z_true_m'].iloc[i]:.3g} m\n$d/\\sigma_d$ = {scene['d_over_sigma_d'].iloc[i]:.3g}")
        ax.set_xlabel("X [m]")
        lo, hi = np.quantile(y[:, 2], [0.002, 0.998])  # limits from the samples, not the (possibly huge) MC ellipse
        ax.set_ylim(lo - 0.15 * (hi - lo), hi + 0.15 * (hi - lo))
        xlo, xhi = np.quantile(y[:, 0], [0.002, 0.998])
        ax.set_xlim(xlo - 0.3 * (xhi - xlo), xhi + 0.3 * (xhi - xlo))
    axes[0].set_ylabel("Z [m]")
    plotting.legend_below(fig, ncol=4)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.input.scene, snakemake.input.moments, list(snakemake.input.propagated), snakemake.output.pdf,
         snakemake.output.png, p.seed, p.samples, p.block_size, p.level, page=snakemake.params.page,
         log_path=snakemake.log[0])
