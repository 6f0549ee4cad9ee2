# The full chapter experiment: `snakemake --cores 2` runs this.
# Every value here is an ASSUMPTION (the chapter's experiment sections are not
# available); see report/tables/setup.csv for the list with reasons.
seed: 20261213

rig:                      # KITTI-like rectified pair (Geiger et al. 2012, seq. 00)
  focal_px: 718.856
  baseline_m: 0.5372
  cx: 607.1928
  cy: 185.2157
  image_width_px: 1241
  image_height_px: 376
  # used only by the distorted and verged geometries (ASSUMPTION: KITTI raw camera 00 lens)
  distortion: [-0.3691481, 0.1968681, 0.001353473, 0.0005677587, -0.06770705]
  vergence_deg: 2.0       # used only by the verged geometries

noise:                    # sub-pixel matcher, isotropic Gaussian
  sigma_px: 0.5
  corr_u: 0.0
  corr_v: 0.0
  model: gaussian         # the chapter's model; the noise-model sweeps below set their own
  dof: 3.0                # ASSUMPTION: a heavy-tailed Student-t (kurtosis undefined, variance 3x the scale's)
  outlier_fraction: 0.1   # ASSUMPTION: ~10 % of real matches are off by more than 1 px (realdata_noise)
  outlier_scale: 10.0     # ASSUMPTION: outliers ten times the inlier sigma
  empirical_scale: 1      # the real pair's errors at scale 1/1 for the empirical model
  calibration:            # the chapter's footnote 1: an exactly known rig (every sigma 0 reproduces its results)
    sigma_focal_px: 0.0
    sigma_baseline_m: 0.0
    sigma_cx_px: 0.0
    sigma_cy_px: 0.0
    sigma_yaw_deg: 0.0
    sigma_pitch_deg: 0.0

defaults:                 # the point every sweep perturbs
  depth_m: 20.0
  lateral_m: 1.0
  height_m: 0.5

estimand:                 # ASSUMPTION: a matcher's valid disparity range d > d_min (see setup.csv)
  d_min_px: 0.25
  sensitivity_d_min_px: [0.0625, 0.125, 0.25, 0.5, 1.0]
  sensitivity_samples: 1048576

montecarlo:
  samples: 10000000
  block_size: 65536
  shards: 4
  groups: 16
  estimator: control_variate   # see setup.csv

methods:
  enabled: [linearised, unscented, second_order, cubature, gauss_hermite, inverse_depth]
  unscented: {alpha: 1.0, beta: 2.0, kappa: 0.0}
  gauss_hermite: {order: 5}
  ut_sweep:
    alpha: [0.001, 0.01, 0.1, 0.3, 0.5, 1.0, 1.5, 2.0]
    beta: [0.0, 2.0]
    kappa: [-1.0, 0.0, 2.0]

metrics:
  coverage_level: 0.95
  coverage_samples: 1000000
  unstable_rel_se: 0.1
  trust_coverage_min: 0.9
  trust_hellinger_max: 0.1
  trust_kl_max: 0.05

scenarios:
  depth:
    description: Depth from 2 m to 160 m in front of the rig (d / sigma_d from 273 down to 3.4).
    sweep: depth_m
    values: {start: 2.0, stop: 160.0, num: 24, spacing: log}
  noise:
    description: Pixel noise from 0.1 px to 3 px at 30 m.
    sweep: sigma_px
    values: {start: 0.1, stop: 3.0, num: 12, spacing: log}
    set: {depth_m: 30.0}
  baseline:
    description: Baseline from 0.1 m to 1.2 m at 30 m.
    sweep: baseline_m
    values: {start: 0.1, stop: 1.2, num: 10, spacing: log}
    set: {depth_m: 30.0}
  lateral:
    description: Lateral position across the field of view at 20 m.
    sweep: lateral_m
    values: {start: -15.0, stop: 15.0, num: 11}
  focal:
    description: Focal length from 300 px to 2000 px at 30 m.
    sweep: focal_px
    values: {start: 300.0, stop: 2000.0, num: 8, spacing: log}
    set: {depth_m: 30.0, lateral_m: 0.5}
  correlation:
    description: Correlated uL-uR noise (a matcher's shared error) at 60 m.
    sweep: corr_u
    values: [-0.5, 0.0, 0.3, 0.6, 0.9]
    set: {depth_m: 60.0}
  distorted:
    description: Depth sweep with noise on distorted pixels, undistorted before triangulation.
    sweep: depth_m
    geometry: distorted
    values: {start: 3.0, stop: 120.0, num: 8, spacing: log}
    set: {lateral_m: 3.0}
    samples: 1048576
  verged_dlt:
    description: Depth sweep on a 2 degree toed-in pair, linear DLT triangulation.
    sweep: depth_m
    geometry: verged_dlt
    values: {start: 3.0, stop: 120.0, num: 8, spacing: log}
    samples: 1048576
  verged_midpoint:
    description: The same toed-in pair, midpoint triangulation.
    sweep: depth_m
    geometry: verged_midpoint
    values: {start: 3.0, stop: 120.0, num: 8, spacing: log}
    samples: 1048576
  verged_rectified:
    description: The same toed-in pair rectified first, then rectified triangulation.
    sweep: depth_m
    geometry: verged_rectified
    values: {start: 3.0, stop: 120.0, num: 8, spacing: log}
    samples: 1048576
  depth_calibrated:
    description: The depth sweep with the focal length, baseline and yaw drawn for every sample (the ensemble view of the calibration uncertainty that moves depth; cx, cy and pitch, which move the point sideways, are left out), at a sub-pixel matcher's sigma.
    sweep: depth_m
    values: {start: 2.0, stop: 160.0, num: 12, spacing: log}
    set: {sigma_px: 0.15}   # ASSUMPTION: a good sub-pixel matcher (realdata_noise measures 0.16-0.2 px)
    calibration: {sigma_focal_px: 0.5, sigma_baseline_m: 0.0005, sigma_yaw_deg: 0.005}   # ASSUMPTION: as calibration_study
    samples: 1048576
  depth_student_t:
    description: The depth sweep under Student-t pixel noise (noise.dof) of scale sigma_px.
    sweep: depth_m
    values: {start: 2.0, stop: 160.0, num: 12, spacing: log}
    noise_model: {model: student_t}
    samples: 1048576
  depth_contaminated:
    description: The depth sweep under Gaussian noise with an outlier component (noise.outlier_fraction, outlier_scale).
    sweep: depth_m
    values: {start: 2.0, stop: 160.0, num: 12, spacing: log}
    noise_model: {model: contaminated}
    samples: 1048576
  depth_empirical:
    description: The depth sweep with disparity errors resampled from the real pair's matches (uL, v Gaussian).
    sweep: depth_m
    values: {start: 2.0, stop: 160.0, num: 12, spacing: log}
    noise_model: {model: empirical}
    samples: 1048576

regime_curves:            # the table advise looks its answers up in (rule ship_regime_curves ships it)
  corr_u: [-0.5, 0.0, 0.5, 0.9]   # ASSUMPTION: the uL-uR correlations of users' matchers (it moves the UT's k)
  noise_models:                   # ASSUMPTION: the heavy-tailed models of the noise-model sweeps
    - {model: student_t, dof: 3.0}
    - {model: contaminated, outlier_fraction: 0.1, outlier_scale: 10.0}
  invariance_samples: 262144      # the table regime_invariance: what the curves ignore, measured
  calibration:                    # the calibrated curves: calibrated answers looked up, not swept
    yaw_ratios: [0.1, 0.2, 0.35, 0.5, 0.75, 1.0]   # ASSUMPTION: f sigma_yaw / sigma_d of well to poorly calibrated rigs
    input_dims: [5, 6, 7, 8, 9, 10]                # 4 pixels and one to six rig parameters
    scale_ratios: [0.005, 0.01, 0.02]              # ASSUMPTION: sqrt((sigma_f/f)^2 + (sigma_b/b)^2) to 2 % (a small chessboard set)
    scale_yaw_ratios: [0.0, 0.2, 0.5, 1.0]         # the yaw ratios tabulated at each scale ratio
    scale_axis_offsets: [0.5]                      # the scale sets again off the axis (f's lateral error)
    cx_ratios: [30.0]                              # ASSUMPTION: every calibrated set again with sigma_cx = 30 sigma_d
    scale_parameters: [focal, baseline]            # the scale sets drawing f, and again (on the axis) drawing b
    samples: 262144

realdata:                 # the noise model against a real pair (ASSUMPTION: this matcher stands for yours)
  dataset: skimage_motorcycle
  scales: [1, 2, 4]
  window_px: 11
  max_features: 1500
  min_distance_px: 4
  ncc_min: 0.8
  peak_ratio_max: 0.9
  lr_max_px: 1.0
  mc_samples: 4096
  dense_stride_px: 3        # dense mode: every third pixel of each row and column matched
  edge_jump_px: 1.0         # ASSUMPTION: a depth edge is a jump of more than 1 px in the matcher's own map
  checkerboard_block_px: 40 # fit / held-out split: 40 px squares at full resolution
  screen_distances_px: [0, 2, 3, 5, 7, 10, 15]
  screen_keep_min: 0.5      # ASSUMPTION: a screening recipe keeps at least half of the matches
  control_seeds: 20         # seeds of the synthetic-Gaussian control
  levels:                   # per-match uncertainty at every level: two scenes, three matchers (table realdata_levels)
    scenes:
      skimage_motorcycle: {scale: 1}
      opencv_aloe:          # Middlebury 2006 Aloe (data/middlebury2006_aloe): matched at 1/2, where the truth's
        scale: 2            # integer rounding is at most 0.14 px
        focal_px: 3740.0    # ASSUMPTION: the Middlebury 2006 page's full-size f; not in the files
        baseline_m: 0.160   # ASSUMPTION: the page's baseline
        doffs_px: 270.0     # ASSUMPTION: Aloe's disparity offset (dmin.txt, not shipped); widths depend on it
    matchers: [own, sgbm, bm]
    stride_px: 3
    checkerboard_block_px: 40
    levels: [0.5, 0.68, 0.8, 0.9, 0.95, 0.99]
    near_edge_px: 3.0       # ASSUMPTION: nearer an edge than 3 px is "not trusted" (model per_match_trusted)
    scale_bins: 5
    texture_window_px: 7
    bootstrap_block_px: 48  # the issue measured misses correlated out to about 40 px
    bootstrap_replicates: 200

calibration_study:        # footnote 1 tested. ASSUMPTIONS: one-sigma parameter uncertainties of the order a stereo
                          # calibration reports (OpenCV's stdDeviationsIntrinsics; repeated calibrations' spread)
  sigma_focal_px: 0.5
  sigma_baseline_m: 0.0005
  sigma_cx_px: 0.5
  sigma_cy_px: 0.5
  sigma_yaw_deg: 0.005
  sigma_pitch_deg: 0.005
  matcher_sigma_px: 0.15  # used where the real-data rules are off
  rigs: 200               # per-rig study: rigs drawn, each kept for every point and sample
  rig_samples: 20000
  rig_depths_m: [2.0, 5.0, 10.0, 20.0, 40.0, 80.0]

calibration_real:         # a real stereo calibration: OpenCV's 13 chessboard pairs (data/opencv_chessboard/README.md)
  square_m: 0.025         # ASSUMPTION: the square size is not in the images (scales b and the depths only)
  verdict_sigma_px: 0.3   # ASSUMPTION: a matcher's pixel sigma on this 640 x 480 rig
