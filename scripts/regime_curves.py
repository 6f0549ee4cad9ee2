"""Rule `regime_curves_part`: one curve set (a noise model at one uL-uR correlation, or a calibrated set at one
yaw ratio f sigma_psi / sigma_d, scale ratio sigma_f / f and cx ratio sigma_cx / sigma_d for several input
dimensions) of the trust criteria against d/sigma_d on on-axis points, dense where the criteria cross their limits:
coverage at every tabulated level and the exact Hellinger distance of each method.

No inputs. Output: results/regime/curves/{part}.parquet (table `regime_curves`); rule `regime_curves`
(scripts/regime_curves_merge.py) joins the parts.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.geometry.noise import noise_model
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.plan import curve_ratios, curve_sets
from stereo_uq.trust.curve_measure import measure_curves


def main(out_path, curves, seed, d_min_px, part, log_path=None, run_config=None):
    log = setup_logging(log_path)
    sets = curve_sets(curves)
    if not 0 <= part < len(sets):
        raise ValueError(f"regime_curves: part {part} is not one of the {len(sets)} curve sets")
    st = sets[part]
    ratios = curve_ratios(curves)
    samples = st.get("samples", curves["samples"])
    log.info("curve set %s: %d points from d/sigma_d = %g to %g, %d samples each%s", st["key"], ratios.size,
             ratios.min(), ratios.max(), samples, f", input dimensions {st['input_dims']}" if "input_dims" in st else "")
    df = measure_curves(ratios, samples, seed, d_min_px=d_min_px, corr_u=st["corr_u"], noise=noise_model(st["noise"]),
                        stream=st["stream"], input_dims=st.get("input_dims"), yaw_ratio=st.get("yaw_ratio", 0.0),
                        scale_ratio=st.get("scale_ratio", 0.0), axis_offset=st.get("axis_offset", 0.0),
                        cx_ratio=st.get("cx_ratio", 0.0), scale_parameter=st.get("scale_parameter", "focal"))
    params = dict(curves, seed=seed, d_min_px=d_min_px)
    io.write_table(df, out_path, "regime_curves", io.provenance(run_config=run_config, params=params, curves=params,
                                                                curve_set=st["key"]))
    log.info("wrote %s (%d rows)", out_path, len(df))


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.output.curves, dict(p.curves), p.seed, p.d_min_px, int(snakemake.wildcards.part), snakemake.log[0],
         run_config=snakemake.config)
