"""Figure `unscented_1d`: the chapter's Figure 3.2 on stereo's own non-linearity, Z = f b / d.

Left: Z(d), the three sigma points (eq. 3.8, n = 1) and their images, p(d).
Right: the exact density of Z (shaded, truncated to d > 0) and the UT Gaussian
(eqs. 3.13-3.14) with the config's alpha, beta, kappa. No inputs; outputs
report/figures/unscented_1d.pdf/.png.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.report import plotting
from stereo_uq.report.illustrate import depth_illustration


def main(pdf, png, focal_px, baseline_m, sigma_px, depth_m, alpha, beta, kappa, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    fig, axes = plotting.subplots(1, 2, aspect=0.55)
    ill = depth_illustration(focal_px, baseline_m, sigma_px, depth_m, method="unscented",
                             alpha=alpha, beta=beta, kappa=kappa)
    c = plotting.method_colour("unscented")
    ill.draw(axes, c, plotting.short_label("unscented"))
    axes[0].plot(ill.sigma_d, ill.sigma_z, "o", color=c, ms=6, label="sigma points")
    for d, z in zip(ill.sigma_d, ill.sigma_z):
        axes[0].plot([d, d], [axes[0].get_ylim()[0], z], color=c, lw=0.6, ls=":")
    plotting.legend_below(fig, ncol=3)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.output.pdf, snakemake.output.png, p.focal_px, p.baseline_m, p.sigma_px, p.depth_m,
         p.alpha, p.beta, p.kappa, page=snakemake.params.page,
         log_path=snakemake.log[0])
