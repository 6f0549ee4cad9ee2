$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Configuration of the stereo-uq pipeline. Every experimental setting is an
  ASSUMPTION: the thesis chapter's own experiment sections are not available.
type: object
additionalProperties: false
required: [scenarios]
definitions:
  point_params:
    type: object
    additionalProperties: false
    description: Point parameters a scenario may override (see stereo_uq.pipeline.scenes.POINT_PARAMS).
    properties:
      depth_m: {type: number, exclusiveMinimum: 0, description: "True depth Z of the point, metres."}
      lateral_m: {type: number, description: "True lateral position X of the point (right positive), metres."}
      height_m: {type: number, description: "True vertical position Y of the point (down positive), metres."}
      sigma_px: {type: number, exclusiveMinimum: 0, description: "Pixel noise scale, pixels (as noise.sigma_px)."}
      corr_u: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 1, description: "Noise correlation of uL with uR."}
      corr_v: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 1, description: "Noise correlation of vL with vR."}
      baseline_m: {type: number, exclusiveMinimum: 0, description: "Stereo baseline, metres."}
      focal_px: {type: number, exclusiveMinimum: 0, description: "Focal length, pixels."}
      vergence_deg: {type: number, minimum: 0, maximum: 60, description: "Total toe-in angle of verged geometries, degrees."}
properties:
  seed:
    type: integer
    minimum: 0
    default: 20261213
    description: Root seed; block k of point i of scenario s is seeded by SeedSequence([seed, key(s), i, k]).
  rig:
    type: object
    additionalProperties: false
    default: {}
    description: >
      The stereo rig (ASSUMPTION - KITTI-like rectified pair, Geiger et al. 2012, sequence 00 calibration).
      Give rig.calibration or the explicit focal_px, baseline_m, cx, cy; where both are given, the file's values
      replace the explicit ones and a note says so (so that --config rig='{calibration: FILE}' works over a
      config that sets them).
    properties:
      calibration:
        description: "A rectified calibration file to read focal_px, baseline_m, cx and cy from: KITTI odometry calib.txt or raw calib_cam_to_cam.txt, OpenCV FileStorage YAML with P1 and P2, or [left, right] ROS CameraInfo YAML files. Its values replace any focal_px, baseline_m, cx and cy given (with a note)."
        oneOf:
          - {type: string}
          - {type: array, items: {type: string}, minItems: 2, maxItems: 2}
      calibration_cameras:
        type: array
        items: {type: integer, minimum: 0, maximum: 3}
        minItems: 2
        maxItems: 2
        default: [0, 1]
        description: "The camera pair of a KITTI calibration file (left, right): [0, 1] grey, [2, 3] colour."
      focal_px: {type: number, exclusiveMinimum: 0, default: 718.856, description: "Focal length, pixels."}
      baseline_m: {type: number, exclusiveMinimum: 0, default: 0.5372, description: "Baseline, metres."}
      cx: {type: number, default: 607.1928, description: "Principal point u, pixels."}
      cy: {type: number, default: 185.2157, description: "Principal point v, pixels."}
      image_width_px: {type: integer, minimum: 1, default: 1241, description: "Image width; points must project inside."}
      image_height_px: {type: integer, minimum: 1, default: 376, description: "Image height; points must project inside."}
      distortion:
        type: array
        items: {type: number}
        minItems: 5
        maxItems: 5
        default: [0.0, 0.0, 0.0, 0.0, 0.0]
        description: "Brown-Conrady (k1, k2, p1, p2, k3), OpenCV order; used by the distorted and verged geometries."
      vergence_deg: {type: number, minimum: 0, maximum: 60, default: 0.0, description: "Total toe-in angle of the verged geometries, degrees."}
  noise:
    type: object
    additionalProperties: false
    default: {}
    description: Pixel measurement noise (ASSUMPTION - isotropic Gaussian, sub-pixel matcher).
    properties:
      sigma_px: {type: number, exclusiveMinimum: 0, default: 0.5, description: "Scale of the pixel noise on each of uL, vL, uR, vR, pixels: the standard deviation of the gaussian model; student_t's standard deviation is sqrt(dof / (dof - 2)) times it, contaminated's sqrt(1 - outlier_fraction + outlier_fraction outlier_scale^2) times it."}
      corr_u: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 1, default: 0.0, description: "Correlation of uL and uR noise."}
      corr_v: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 1, default: 0.0, description: "Correlation of vL and vR noise."}
      model: {enum: [gaussian, student_t, contaminated, empirical], default: gaussian, description: "Distribution of the pixel noise the Monte Carlo draws (sigma_px is its scale): gaussian (the chapter's), student_t (multivariate t, dof), contaminated (a Gaussian with an outlier component, outlier_fraction and outlier_scale) or empirical (disparity errors resampled from the real-data matches at realdata scale empirical_scale). Scenarios may set their own (scenarios.NAME.noise_model). The propagators get the model's covariance where it exists, its scale otherwise."}
      dof: {type: number, exclusiveMinimum: 0, maximum: 1000, default: 3.0, description: "Degrees of freedom of the student_t model (no covariance at or below 2)."}
      outlier_fraction: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.1, description: "Probability of the outlier component of the contaminated model."}
      outlier_scale: {type: number, minimum: 1, maximum: 1000, default: 10.0, description: "Standard deviation of the outlier component over sigma_px (contaminated model)."}
      empirical_scale: {type: integer, minimum: 1, default: 1, description: "The realdata scale whose measured disparity errors the empirical model resamples (one of realdata.scales)."}
      calibration:
        type: object
        additionalProperties: false
        default: {}
        description: "One-sigma uncertainties of the rectified rig's parameters (ASSUMPTION; every default 0 is the chapter's footnote 1, an exactly known rig, and reproduces its results bit for bit). Where any is non-zero the Monte Carlo draws a rig for every sample with the pixels (the ensemble view) and every method propagates the augmented input (pixels, parameters), n = 4 + k; Gaussian pixel noise and rectified scenarios only. Scenarios may set their own (scenarios.NAME.calibration). Where realistic figures come from: the parameter standard deviations a stereo calibration reports (OpenCV's calibrateCamera stdDeviationsIntrinsics, stereoCalibrate's per-view errors), or the spread of repeated calibrations."
        properties:
          sigma_focal_px: {type: number, minimum: 0, default: 0.0, description: "Focal length, pixels (shared by both cameras)."}
          sigma_baseline_m: {type: number, minimum: 0, default: 0.0, description: "Baseline, metres."}
          sigma_cx_px: {type: number, minimum: 0, default: 0.0, description: "Principal point cx, pixels (shared): shifts X, not Z."}
          sigma_cy_px: {type: number, minimum: 0, default: 0.0, description: "Principal point cy, pixels (shared): shifts Y, not Z."}
          sigma_yaw_deg: {type: number, minimum: 0, default: 0.0, description: "Relative yaw of the right camera left after rectification, degrees: uR* = cx + f tan(atan((uR - cx) / f) - psi), a disparity offset f tan(psi) at the image centre growing as f (1 + a^2) psi with a = (uR - cx) / f; moves Z like disparity noise."}
          sigma_pitch_deg: {type: number, minimum: 0, default: 0.0, description: "Relative pitch (vertical misalignment), degrees: vR* = cy + f tan(atan((vR - cy) / f) - phi) moves the row mean and so Y only; Z and X do not change (a real matcher's row search would also suffer, which this model does not describe)."}
  defaults:
    type: object
    additionalProperties: false
    default: {}
    description: The point every sweep perturbs (ASSUMPTION).
    properties:
      depth_m: {type: number, exclusiveMinimum: 0, default: 20.0, description: "Depth Z, metres."}
      lateral_m: {type: number, default: 1.0, description: "Lateral X, metres."}
      height_m: {type: number, default: 0.5, description: "Vertical Y (down positive), metres."}
  estimand:
    type: object
    additionalProperties: false
    default: {}
    description: >
      The declared estimand (ASSUMPTION). No moment of Z exists for Gaussian disparity (its density at d = 0
      is positive), so every reported moment is of the point conditioned on the matcher's valid range
      d > d_min_px, in the Monte Carlo, the quadrature reference, the exact density, the metrics and advise.
    properties:
      d_min_px: {type: number, exclusiveMinimum: 0, default: 0.25, description: "Smallest valid disparity, pixels: samples with d <= d_min_px are rejected and counted (points beyond Z_max = f b / d_min_px are dropped)."}
      sensitivity_d_min_px:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 1
        default: [0.0625, 0.25, 1.0]
        description: "Values of d_min_px for the table of how the trust thresholds move with the estimand (a quick sweep on the configured rig)."
      sensitivity_samples: {type: integer, minimum: 65536, default: 262144, description: "Monte Carlo samples per point of that quick sweep."}
  montecarlo:
    type: object
    additionalProperties: false
    default: {}
    description: Monte Carlo ground truth.
    properties:
      samples: {type: integer, minimum: 1000, default: 10000000, description: "Samples per point (accepted + rejected)."}
      block_size: {type: integer, minimum: 256, maximum: 4194304, default: 65536, description: "Samples per seeded block; fixes the random stream and bounds memory."}
      shards: {type: integer, minimum: 1, maximum: 1024, default: 4, description: "Jobs per scenario; results do not depend on it. A plain-estimator scenario whose diagnostics judge all of its blocks (metrics.coverage_samples >= its samples) has them drawn once by its metrics job, and its shards are empty."}
      groups: {type: integer, minimum: 2, maximum: 256, default: 16, description: "Jackknife groups of blocks for MC uncertainty of every metric."}
      estimator: {enum: [plain, control_variate], default: control_variate, description: "Monte Carlo estimator of the moments: plain, or antithetic pairs with a second-order Taylor control variate (rectified scenarios; per point it falls back to plain where that is more precise; other geometries use plain)."}
  methods:
    type: object
    additionalProperties: false
    default: {}
    description: Propagators compared against Monte Carlo.
    properties:
      enabled:
        type: array
        items: {enum: [linearised, unscented, second_order, cubature, gauss_hermite, inverse_depth]}
        minItems: 1
        uniqueItems: true
        default: [linearised, unscented, inverse_depth]
        description: "Which propagators run; inverse_depth is linearised propagation into (X/Z, Y/Z, 1/Z), exact for a rectified rig under Gaussian pixel noise."
      unscented:
        type: object
        additionalProperties: false
        default: {}
        description: Scaled UT parameters (eqs. 3.9-3.11).
        properties:
          alpha: {type: number, exclusiveMinimum: 0, maximum: 10, default: 1.0, description: "Spread of the sigma points."}
          beta: {type: number, default: 2.0, description: "Prior knowledge of the distribution (2 is optimal for Gaussians)."}
          kappa: {type: number, default: 0.0, description: "Secondary scaling; n + lambda = alpha^2 (n + kappa) must be > 0."}
      ut_sweep:
        type: object
        additionalProperties: false
        default: {}
        description: The UT parameter study (figure ut_parameters) on every depth sweep.
        properties:
          alpha: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1, default: [0.001, 0.01, 0.1, 0.3, 0.5, 1.0, 1.5, 2.0], description: "Values of alpha."}
          beta: {type: array, items: {type: number}, minItems: 1, default: [0.0, 2.0], description: "Values of beta."}
          kappa: {type: array, items: {type: number, exclusiveMinimum: -4}, minItems: 1, default: [-1.0, 0.0, 2.0], description: "Values of kappa (> -4 so that n + lambda > 0)."}
      gauss_hermite:
        type: object
        additionalProperties: false
        default: {}
        properties:
          order: {type: integer, minimum: 1, maximum: 20, default: 5, description: "Nodes per dimension (order^4 points)."}
        description: Tensor-product Gauss-Hermite quadrature.
  metrics:
    type: object
    additionalProperties: false
    default: {}
    description: How methods are scored.
    properties:
      coverage_level: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.95, description: "Probability of the ellipsoid whose coverage is measured."}
      coverage_samples: {type: integer, minimum: 1000, default: 1000000, description: "MC samples (the run's first blocks) used for coverage and quantiles."}
      unstable_rel_se: {type: number, exclusiveMinimum: 0, default: 0.1, description: "Flag a point when the jackknife relative s.e. of its depth variance exceeds this."}
      trust_coverage_min: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.9, description: "A method is trusted while its ellipsoid covers at least this fraction of samples."}
      trust_hellinger_max: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.1, description: "... and the Hellinger distance between the exact distribution and its Gaussian stays at most this (rectified rigs)."}
      trust_kl_max: {type: number, exclusiveMinimum: 0, default: 0.05, description: "Limit of the reported (not trust-deciding) moment criterion KL(MC || method) on the declared estimand, nats."}
  scenarios:
    type: object
    minProperties: 1
    description: Named sweeps; each varies one point parameter and takes the rest from the defaults.
    additionalProperties:
      type: object
      additionalProperties: false
      required: [sweep, values]
      properties:
        description: {type: string, description: "What the sweep shows (used in the report)."}
        sweep: {enum: [depth_m, lateral_m, height_m, sigma_px, corr_u, corr_v, baseline_m, focal_px, vergence_deg], description: "The swept point parameter."}
        values:
          description: "A list of values, or {start, stop, num, spacing: linear|log}."
          oneOf:
            - type: array
              items: {type: number}
              minItems: 1
            - type: object
              additionalProperties: false
              required: [start, stop, num]
              properties:
                start: {type: number}
                stop: {type: number}
                num: {type: integer, minimum: 1}
                spacing: {enum: [linear, log], default: linear}
        set: {$ref: "#/definitions/point_params"}
        geometry: {enum: [rectified, distorted, verged_dlt, verged_midpoint, verged_rectified], default: rectified, description: "Measurement model."}
        samples: {type: integer, minimum: 1000, description: "Monte Carlo samples per point for this scenario (default montecarlo.samples); for slow geometries."}
        noise_model:
          type: object
          additionalProperties: false
          description: "This scenario's pixel noise model: any of noise.model, dof, outlier_fraction, outlier_scale, empirical_scale (the rest from noise)."
          properties:
            model: {enum: [gaussian, student_t, contaminated, empirical], description: "As noise.model."}
            dof: {type: number, exclusiveMinimum: 0, maximum: 1000, description: "As noise.dof."}
            outlier_fraction: {type: number, minimum: 0, exclusiveMaximum: 1, description: "As noise.outlier_fraction."}
            outlier_scale: {type: number, minimum: 1, maximum: 1000, description: "As noise.outlier_scale."}
            empirical_scale: {type: integer, minimum: 1, description: "As noise.empirical_scale."}
        calibration:
          type: object
          additionalProperties: false
          description: "This scenario's calibration uncertainty: any of the keys of noise.calibration (the rest from noise.calibration)."
          properties:
            sigma_focal_px: {type: number, minimum: 0, description: "As noise.calibration.sigma_focal_px."}
            sigma_baseline_m: {type: number, minimum: 0, description: "As noise.calibration.sigma_baseline_m."}
            sigma_cx_px: {type: number, minimum: 0, description: "As noise.calibration.sigma_cx_px."}
            sigma_cy_px: {type: number, minimum: 0, description: "As noise.calibration.sigma_cy_px."}
            sigma_yaw_deg: {type: number, minimum: 0, description: "As noise.calibration.sigma_yaw_deg."}
            sigma_pitch_deg: {type: number, minimum: 0, description: "As noise.calibration.sigma_pitch_deg."}
  regime_curves:
    type: object
    additionalProperties: false
    default: {}
    description: "The trust criteria of every method against d/sigma_d on on-axis points (coverage at several ellipsoid levels, the exact Hellinger distance): the table advise and triangulate_with_uncertainty look their answers up in (shipped with the library by the rule ship_regime_curves)."
    properties:
      ratio_min: {type: number, exclusiveMinimum: 1, default: 3.0, description: "Smallest d/sigma_d of the curves."}
      ratio_max: {type: number, exclusiveMinimum: 1, default: 80.0, description: "Largest d/sigma_d of the curves."}
      points: {type: integer, minimum: 4, maximum: 400, default: 32, description: "Log-spaced points between ratio_min and ratio_max."}
      dense:
        type: array
        items: {type: array, items: {type: number, exclusiveMinimum: 1}, minItems: 2, maxItems: 2}
        default: [[3.0, 4.6], [4.5, 6.5], [9.0, 14.0]]
        description: "d/sigma_d ranges sampled densely (where the criteria cross their limits; 3-4.6: where the sigma-point methods fail at loose Hellinger limits, a steep bend that a coarse grid interpolates wrongly)."
      dense_points: {type: integer, minimum: 0, maximum: 200, default: 12, description: "Extra log-spaced points in each dense range."}
      samples: {type: integer, minimum: 4096, default: 1048576, description: "Monte Carlo samples per point (the diagnostics' samples)."}
      corr_u:
        type: array
        items: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 1}
        minItems: 1
        uniqueItems: true
        default: [-0.5, 0.0, 0.5, 0.9]
        description: "The uL-uR noise correlations the Gaussian curves are tabulated at (ASSUMPTION: the range users' matchers have; must include 0). It moves the sigma-point methods' thresholds (stereo_uq.trust.curves); the lookup interpolates linearly between these values and falls back to a sweep outside them."
      noise_models:
        type: array
        items:
          type: object
          additionalProperties: false
          required: [model]
          properties:
            model: {enum: [gaussian, student_t, contaminated], description: "An elliptical pixel noise model (the exact density, and so the Hellinger criterion, exists)."}
            dof: {type: number, exclusiveMinimum: 0, maximum: 1000, description: "As noise.dof."}
            outlier_fraction: {type: number, minimum: 0, exclusiveMaximum: 1, description: "As noise.outlier_fraction."}
            outlier_scale: {type: number, minimum: 1, maximum: 1000, description: "As noise.outlier_scale."}
        default: [{model: student_t, dof: 3.0}, {model: contaminated, outlier_fraction: 0.1, outlier_scale: 10.0}]
        description: "More pixel noise models with curves of their own (at corr_u = 0; d/sigma_d by the model's scale), the table's noise_model key (ASSUMPTION: the heavy-tailed models of the noise-model sweeps)."
      invariance_samples: {type: integer, minimum: 4096, default: 262144, description: "Monte Carlo samples per point of the invariance table (rule regime_invariance), which measures how far the thresholds move with what the table ignores."}
      calibration:
        type: object
        additionalProperties: false
        default: {}
        description: "The calibrated curves: Gaussian pixel noise (corr_u = 0) with the rig's yaw drawn for every sample, tabulated by the yaw ratio f sigma_psi / sigma_d, by the scale ratio sqrt((sigma_f / f)^2 + (sigma_b / b)^2) and by the dimension n of the input the methods propagate (4 pixels and the rig parameters drawn; the sigma-point methods spread their points by sqrt(n)), so that advise and triangulate_with_uncertainty look a calibrated answer up instead of running a sweep. The other parameters enter within the bounds of stereo_uq.trust.curves.CALIBRATION_BOUNDS, measured by the invariance table."
        properties:
          yaw_ratios:
            type: array
            items: {type: number, exclusiveMinimum: 0, maximum: 5}
            uniqueItems: true
            default: [0.1, 0.2, 0.35, 0.5, 0.75, 1.0]
            description: "The yaw ratios f sigma_psi / sigma_d tabulated besides 0 (ASSUMPTION: a well to a poorly calibrated rig against a sub-pixel to a pixel matcher; the lookup interpolates linearly and sweeps above the largest)."
          input_dims:
            type: array
            items: {type: integer, minimum: 5, maximum: 10}
            uniqueItems: true
            default: [5, 6, 7, 8, 9, 10]
            description: "The input dimensions n tabulated (one to six rig parameters); empty: no calibrated curves."
          scale_ratios:
            type: array
            items: {type: number, exclusiveMinimum: 0, maximum: 0.1}
            uniqueItems: true
            default: [0.005, 0.01, 0.02]
            description: "The scale ratios s = sqrt((sigma_f / f)^2 + (sigma_b / b)^2) tabulated besides 0 (ASSUMPTION: to 2 % of f or b, what a calibration from a small chessboard set gives). On the axis f and b both move the depth by the factor (1 + df / f)(1 + db / b) (b moves X and Y too); each set draws the focal length at sigma_f / f = s, and the invariance table measures the baseline in its place. The lookup interpolates in s between these and 0, and sweeps above the largest."
          scale_yaw_ratios:
            type: array
            items: {type: number, minimum: 0, maximum: 5}
            uniqueItems: true
            default: [0.0, 0.2, 0.5, 1.0]
            description: "The yaw ratios of the sets at each scale ratio (must include 0 and the largest of yaw_ratios for every yaw ratio to be answered at every scale)."
          scale_axis_offsets:
            type: array
            items: {type: number, exclusiveMinimum: 0, maximum: 1}
            uniqueItems: true
            default: [0.5]
            description: "Each scale-ratio set again with the points off the axis, at a = (u_R - c_x) / f in the right image. Off the axis the focal length's error moves the depth but not X: a lateral error that grows with a sigma_f until it swamps the pixels' lateral noise, after which a larger a changes nothing (an output map). triangulate_with_uncertainty and advise's off-axis columns take the more cautious of the on-axis and these sets wherever |a| sigma_f exceeds a tenth of the pixels' lateral sigma (stereo_uq.trust.curves)."
          cx_ratios:
            type: array
            items: {type: number, exclusiveMinimum: 0}
            uniqueItems: true
            default: []
            description: "Every calibrated set again with the principal point drawn, sigma_cx = cx_ratio sigma_d (the twin sets, column cx_ratio). cx moves X alone, at the nominal depth: linearisation, second order and Gauss-Hermite do not see it (exact), the unscented transform's and cubature's points along it do (their thresholds move by about 5 % at H 0.3 and 30 % at coverage 0.94, saturated from sigma_cx = sigma_d on). A calibrated lookup with sigma_cx beyond CALIBRATION_BOUNDS takes the more cautious of the sets without cx and the twins of the largest ratio, with the span of both intervals, up to that ratio (stereo_uq.trust.curves)."
          scale_parameters:
            type: array
            items: {type: string, enum: [focal, baseline]}
            uniqueItems: true
            minItems: 1
            default: [focal]
            description: "Which parameter the scale-ratio sets draw: focal (sigma_f / f = the ratio; on and off the axis) and, with baseline, every on-axis scale set again drawing sigma_b / b instead (column baseline_share; the baseline's error moves a point along its ray, so these hold off the axis too). On the axis both scale the depth alike, but the baseline scales X and Y with it: the swap moved the thresholds by 5.8 % at the chapter's limits and 15 % at the strictest in a measurement of b alone, and the tabulated sets differ by 3.9 % and 19.7 % (table regime_invariance). A lookup whose scale ratio is at least 99 % one parameter's reads that parameter's sets; one of both, the more cautious of both (stereo_uq.trust.curves)."
          samples: {type: integer, minimum: 4096, default: 262144, description: "Monte Carlo samples per point of a calibrated set; its Hellinger distance is judged on every one of them (the pipeline's calibrated scenarios judge it on their first stereo_uq.groundtruth.ensemble.ENSEMBLE_HELLINGER_SAMPLES)."}
      reuse_shipped: {type: boolean, default: true, description: "Where these settings (with the seed and estimand.d_min_px) are exactly those the curves shipped with stereo_uq were computed with, rule regime_curves copies the shipped curves instead of recomputing the same numbers; false recomputes them (before shipping new curves after a change of the code)."}
  calibration_study:
    type: object
    additionalProperties: false
    default: {}
    description: "The chapter's footnote 1 tested, linearised: the share of var(Z) that the uncertainty of the rectified rig's parameters causes beside the pixel noise, against depth (on-axis points). ASSUMPTIONS: one-sigma uncertainties of the order a stereo calibration reports. These sigmas serve the linearised share study and the per-rig study (rule calibration_rigs); the Monte Carlo draws the parameters in scenarios with noise.calibration or scenarios.NAME.calibration."
    properties:
      sigma_focal_px: {type: number, minimum: 0, default: 0.5, description: "One-sigma uncertainty of the focal length, pixels."}
      sigma_baseline_m: {type: number, minimum: 0, default: 0.0005, description: "One-sigma uncertainty of the baseline, metres."}
      sigma_cx_px: {type: number, minimum: 0, default: 0.5, description: "One-sigma uncertainty of the principal point cx, pixels."}
      sigma_cy_px: {type: number, minimum: 0, default: 0.5, description: "One-sigma uncertainty of the principal point cy, pixels."}
      sigma_yaw_deg: {type: number, minimum: 0, default: 0.005, description: "One-sigma relative yaw of the right camera left after rectification, degrees (a disparity offset of about f tan(psi))."}
      sigma_pitch_deg: {type: number, minimum: 0, default: 0.005, description: "One-sigma relative pitch (vertical misalignment), degrees: it moves Y, not Z."}
      matcher_sigma_px: {type: number, exclusiveMinimum: 0, default: 0.15, description: "Pixel sigma of a sub-pixel matcher, used where the real-data rules are off (otherwise their robust sigma / sqrt(2))."}
      depth_min_m: {type: number, exclusiveMinimum: 0, default: 1.0, description: "Nearest depth of the study, metres."}
      depth_max_m: {type: number, exclusiveMinimum: 0, default: 200.0, description: "Farthest depth of the study, metres."}
      points: {type: integer, minimum: 4, maximum: 1000, default: 60, description: "Log-spaced depths."}
      rigs: {type: integer, minimum: 2, maximum: 100000, default: 200, description: "Rigs of the per-rig study (rule calibration_rigs): each draws its calibration error once and keeps it for every point and sample."}
      rig_samples: {type: integer, minimum: 1000, default: 20000, description: "Pixel-noise samples per rig and depth of the per-rig study."}
      rig_depths_m:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 1
        default: [2.0, 5.0, 10.0, 20.0, 40.0, 80.0]
        description: "Depths of the per-rig study (on-axis points), metres."
  calibration_real:
    type: object
    additionalProperties: false
    default: {}
    description: "A real stereo calibration (rules calibration_real, calibration_real_verdict): the shipped chessboard pairs calibrated with OpenCV, the covariance of every parameter from the optimisation's Jacobian and from a bootstrap over views, the rectified rig's six parameters, and each method's trusted depth on that rig with the assumed (calibration_study) and the real sigmas."
    properties:
      folder: {type: string, default: data/opencv_chessboard, description: "The pairs: leftNN.jpg and rightNN.jpg with a SHA256SUMS file (the shipped set: 13 pairs from Debian's opencv-doc 4.6.0+dfsg-12)."}
      board:
        type: array
        items: {type: integer, minimum: 2}
        minItems: 2
        maxItems: 2
        default: [9, 6]
        description: "Inner corners per row and per column of the chessboard."
      square_m: {type: number, exclusiveMinimum: 0, default: 0.025, description: "ASSUMPTION (not in the images): the board's square size, metres. It scales the baseline and the trusted depths; sigma_b/b, the angles and every pixel quantity do not depend on it."}
      bootstrap_replicates: {type: integer, minimum: 10, maximum: 100000, default: 200, description: "Re-calibrations on views drawn with replacement."}
      verdict_sigma_px: {type: number, exclusiveMinimum: 0, default: 0.3, description: "ASSUMPTION: the pixel sigma of a matcher on this rig, for the verdict, pixels."}
      verdict_methods:
        type: array
        items: {type: string}
        minItems: 1
        default: [linearised, unscented, inverse_depth]
        description: "Propagators whose trusted depth the verdict compares."
      verdict_samples: {type: integer, minimum: 65536, default: 131072, description: "Monte Carlo samples per sweep point of the verdict (at least 8 jackknife groups of 8192)."}
      verdict_ratios: {type: integer, minimum: 4, maximum: 256, default: 16, description: "Sweep points in d / sigma_d of the verdict."}
  realdata:
    type: object
    additionalProperties: false
    default: {}
    description: "The noise model tested on a real stereo pair with ground truth: sparse matching, error statistics and the coverage of each method's 95 % depth interval on the real matches."
    properties:
      enabled: {type: boolean, default: true, description: "Run the real-data rules (tables realdata_noise, realdata_coverage and their figures)."}
      dataset: {type: string, default: skimage_motorcycle, description: "skimage_motorcycle (the Middlebury 2014 motorcycle pair scikit-image ships, down-sampled by 4) or a Middlebury 2014 scene folder (im0.png, im1.png, disp0.pfm, calib.txt)."}
      scales:
        type: array
        items: {type: integer, minimum: 1, maximum: 16}
        minItems: 1
        uniqueItems: true
        default: [1, 2, 4]
        description: "Down-sampling factors of the pair to match at (1: as read)."
      window_px: {type: integer, minimum: 3, maximum: 31, default: 11, description: "NCC window (odd), pixels."}
      max_features: {type: integer, minimum: 10, maximum: 100000, default: 1500, description: "Strongest Harris corners matched per scale."}
      min_distance_px: {type: integer, minimum: 1, maximum: 100, default: 4, description: "Smallest distance between two features, pixels."}
      ncc_min: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 1, default: 0.8, description: "Reject a match whose best NCC is below this."}
      peak_ratio_max: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.9, description: "Reject a match whose second NCC peak (outside the best +- 1 px) exceeds this fraction of the best."}
      lr_max_px: {type: number, minimum: 0, default: 1.0, description: "Reject a match whose right-to-left match lands further than this from the feature, pixels."}
      search_margin_px: {type: number, minimum: 0, default: 3.0, description: "The disparity search range is the scene's true range widened by this on both sides, pixels (a matcher told the depth range)."}
      occlusion_jump_px: {type: number, exclusiveMinimum: 0, default: 1.0, description: "A feature is near_occlusion where the true disparity within its window is missing or varies by more than this, pixels."}
      mc_samples: {type: integer, minimum: 256, maximum: 1048576, default: 4096, description: "Monte Carlo samples per real match for the Monte Carlo depth interval."}
      dense_stride_px: {type: integer, minimum: 1, maximum: 32, default: 3, description: "Dense mode of the matcher: every pixel of a grid with this stride (pixels of each scale) is matched with the same checks as the corners; its map gives every match its edge distance (table realdata_screening)."}
      edge_jump_px: {type: number, exclusiveMinimum: 0, default: 1.0, description: "A depth edge of the matcher's own disparity map (its holes filled with the nearest match) is a jump of more than this between neighbouring grid pixels, pixels of disparity (stereo_uq.realdata.edges.edge_distance)."}
      checkerboard_block_px: {type: integer, minimum: 4, maximum: 1000, default: 40, description: "Square size of the checkerboard that splits each image into a fit half and a held-out half, pixels of the full-resolution image (divided by the scale, at least 8)."}
      screen_distances_px:
        type: array
        items: {type: number, minimum: 0}
        minItems: 1
        default: [0, 2, 3, 5, 7, 10, 15]
        description: "Candidate screening distances (pixels of each scale): matches nearer an edge are dropped; the one whose calibrated sigma of the kept fit-half matches is smallest is chosen."
      screen_keep_min: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5, description: "A screening distance must keep at least this share of the fit half's matches."}
      control_seeds: {type: integer, minimum: 1, maximum: 1000, default: 20, description: "Seeds of the synthetic-Gaussian control (table realdata_coverage reports the mean coverage over them and its standard error)."}
      levels:
        type: object
        additionalProperties: false
        default: {}
        description: "Per-match uncertainty at every level (rules realdata_levels_matches, realdata_levels; table realdata_levels): three matchers on every scene, a scale per match from the matcher's own evidence, split conformal intervals, held out and across scenes, with block-bootstrap standard errors (stereo_uq.realdata.levels)."
        properties:
          scenes:
            type: object
            minProperties: 1
            default: {skimage_motorcycle: {scale: 1}, opencv_aloe: {scale: 2}}
            description: "Scene -> how it is matched: skimage_motorcycle (scikit-image's Middlebury 2014 pair), opencv_aloe (Middlebury 2006 Aloe, shipped in data/middlebury2006_aloe) or a Middlebury 2014 folder. Cross-scene rows need two or more."
            additionalProperties:
              type: object
              additionalProperties: false
              required: [scale]
              properties:
                scale: {type: integer, minimum: 1, maximum: 16, description: "Down-sampling factor the scene is matched at."}
                focal_px: {type: number, exclusiveMinimum: 0, description: "A 2006 scene's focal length at full size, px (ASSUMPTION; default 3740, the Middlebury 2006 page's)."}
                baseline_m: {type: number, exclusiveMinimum: 0, description: "A 2006 scene's baseline, m (ASSUMPTION; default 0.160)."}
                doffs_px: {type: number, minimum: 0, description: "A 2006 scene's disparity offset at full size, px (ASSUMPTION; default 270). Widths in metres depend on it, coverage does not."}
          matchers:
            type: array
            items: {enum: [own, sgbm, bm]}
            minItems: 1
            uniqueItems: true
            default: [own, sgbm, bm]
            description: "own (the project's NCC matcher), sgbm (OpenCV StereoSGBM), bm (OpenCV StereoBM)."
          stride_px: {type: integer, minimum: 1, maximum: 32, default: 3, description: "Every match of a grid with this stride (px of the matched scale) is evaluated; the own matcher matches only those."}
          checkerboard_block_px: {type: integer, minimum: 8, maximum: 1000, default: 40, description: "Squares of the fit / held-out checkerboard, px of the matched scale (at least the errors' correlation length)."}
          levels:
            type: array
            items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
            minItems: 1
            uniqueItems: true
            default: [0.5, 0.68, 0.8, 0.9, 0.95, 0.99]
            description: "Nominal levels of every interval."
          near_edge_px: {type: number, minimum: 0, default: 3.0, description: "ASSUMPTION: a match nearer a depth edge of its matcher's own map than this (px) is flagged as not trusted by the per_match_trusted model."}
          scale_bins: {type: integer, minimum: 1, maximum: 50, default: 5, description: "Mondrian classes of the conformal calibration: equal-count ranges of the per-match scale."}
          texture_window_px: {type: integer, minimum: 3, maximum: 63, default: 7, description: "Square whose grey-value standard deviation is a match's texture evidence, px."}
          bootstrap_block_px: {type: number, minimum: 1, default: 48, description: "Smallest square of the spatial block bootstrap of every coverage's standard error, px of the matched scale (the misses' correlation length where that is longer)."}
          bootstrap_replicates: {type: integer, minimum: 20, maximum: 100000, default: 200, description: "Replicates of the block bootstrap."}
  report:
    type: object
    additionalProperties: false
    default: {}
    description: Settings of the chapter figures and text.
    properties:
      illustration_depth_m: {type: number, exclusiveMinimum: 0, default: 100.0, description: "Depth of the one-dimensional illustrations (chapter Figs. 3.1-3.2 redone), metres."}
      text_width_pt: {type: number, minimum: 200, maximum: 700, default: 455.24, description: "Text width of the thesis page in TeX points (1/72.27 in); every figure is drawn this wide and report/chapter3.tex uses it. Default: A4 with 2.5 cm margins (16 cm)."}
      font_size_pt: {enum: [10, 11, 12], default: 11, description: "Body font size of the thesis in points: figure labels use it (tick labels and legends one point less) and report/chapter3.tex is set in it."}
      chapter_pdf: {type: boolean, default: false, description: "Whether the default target compiles report/chapter3.pdf (needs pdflatex: Debian texlive-latex-base texlive-latex-recommended). A choice of the config, not of the machine: true without pdflatex stops before any job with this key named; the target `chapter` builds the PDF either way."}
      runtime_batch_points: {type: integer, minimum: 1000, maximum: 10000000, default: 100000, description: "Points in the one vectorised call per method that the runtime table times (the depth sweep's points, repeated): per-point costs of a batch this size, not of the few points a sweep has; fewer for a method whose call would take over 0.5 s (the table says how many)."}
