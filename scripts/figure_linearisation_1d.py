"""Figure `linearisation_1d`: the chapter's Figure 3.1 on stereo's own non-linearity, Z = f b / d.

The disparity is Gaussian, d ~ N(f b / Z0, sigma_d^2), with the rig, noise and
depth of the config. Left: Z(d), its tangent at the mean, and p(d). Right: the
exact density of Z (shaded, change of variables, truncated to d > 0) and the
linearised Gaussian (eqs. 3.6-3.7). No inputs; outputs report/figures/linearisation_1d.pdf/.png.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.report import plotting
from stereo_uq.report.illustrate import depth_illustration


def main(pdf, png, focal_px, baseline_m, sigma_px, depth_m, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    fig, axes = plotting.subplots(1, 2, aspect=0.55)
    ill = depth_illustration(focal_px, baseline_m, sigma_px, depth_m, method="linearised")
    ill.draw(axes, plotting.method_colour("linearised"), plotting.short_label("linearised"))
    axes[0].plot(ill.d_grid, ill.tangent, color=plotting.method_colour("linearised"), lw=1.2, label="tangent at mean")
    plotting.legend_below(fig, ncol=3)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.output.pdf, snakemake.output.png, p.focal_px, p.baseline_m, p.sigma_px, p.depth_m,
         page=snakemake.params.page,
         log_path=snakemake.log[0])
