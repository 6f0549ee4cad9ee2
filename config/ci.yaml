# Small version of the chapter experiment for CI and tests (well under a minute).
# Same scenarios, fewer points and samples.
seed: 20261213

rig:
  focal_px: 718.856
  baseline_m: 0.5372
  cx: 607.1928
  cy: 185.2157
  image_width_px: 1241
  image_height_px: 376
  distortion: [-0.3691481, 0.1968681, 0.001353473, 0.0005677587, -0.06770705]
  vergence_deg: 2.0

noise:
  sigma_px: 0.5
  dof: 3.0
  outlier_fraction: 0.1
  outlier_scale: 10.0
  calibration: {}         # every sigma 0: the chapter's exactly known rig

defaults:
  depth_m: 20.0
  lateral_m: 1.0
  height_m: 0.5

estimand:
  d_min_px: 0.25
  sensitivity_d_min_px: [0.0625, 0.25, 1.0]
  sensitivity_samples: 131072

montecarlo:
  samples: 100000
  block_size: 8192
  shards: 1               # 100k samples a point: one job each (the results are the same bits for any count)
  groups: 8
  estimator: control_variate

methods:
  enabled: [linearised, unscented, second_order, cubature, gauss_hermite, inverse_depth]
  ut_sweep:
    alpha: [0.001, 0.1, 1.0]
    beta: [2.0]
    kappa: [0.0]

metrics:
  coverage_samples: 50000

scenarios:
  depth:
    description: Depth from 2 m to 160 m (CI size).
    sweep: depth_m
    values: {start: 2.0, stop: 160.0, num: 6, spacing: log}
  noise:
    description: Pixel noise from 0.1 px to 3 px at 30 m (CI size).
    sweep: sigma_px
    values: [0.1, 0.5, 3.0]
    set: {depth_m: 30.0}
  baseline:
    description: Baseline from 0.1 m to 1.2 m at 30 m (CI size).
    sweep: baseline_m
    values: [0.1, 0.5372, 1.2]
    set: {depth_m: 30.0}
  lateral:
    description: Lateral position at 20 m (CI size).
    sweep: lateral_m
    values: [-15.0, 0.0, 15.0]
  verged_dlt:
    description: Toed-in pair, DLT (CI size).
    sweep: depth_m
    geometry: verged_dlt
    values: [5.0, 40.0]
    samples: 65536

  depth_calibrated:
    description: The depth sweep with the focal length, baseline and yaw drawn for every sample (the ensemble view of the calibration uncertainty that moves depth; cx, cy and pitch, which move the point sideways, are left out), at a sub-pixel matcher's sigma.
    sweep: depth_m
    values: [4.0, 20.0, 80.0]
    set: {sigma_px: 0.15}   # ASSUMPTION: a good sub-pixel matcher (realdata_noise measures 0.16-0.2 px)
    calibration: {sigma_focal_px: 0.5, sigma_baseline_m: 0.0005, sigma_yaw_deg: 0.005}   # ASSUMPTION: as calibration_study
    samples: 65536
  depth_student_t:
    description: Depth sweep under Student-t noise (CI size).
    sweep: depth_m
    values: [4.0, 40.0, 160.0]
    noise_model: {model: student_t}
    samples: 65536
  depth_contaminated:
    description: Depth sweep under contaminated Gaussian noise (CI size).
    sweep: depth_m
    values: [4.0, 40.0, 160.0]
    noise_model: {model: contaminated}
    samples: 65536
  depth_empirical:
    description: Depth sweep with the real pair's disparity errors (CI size).
    sweep: depth_m
    values: [4.0, 40.0, 160.0]
    noise_model: {model: empirical}
    samples: 65536

regime_curves:
  points: 8
  dense_points: 3
  samples: 32768
  corr_u: [0.0, 0.5]
  noise_models: [{model: student_t, dof: 3.0}]
  invariance_samples: 16384
  calibration: {yaw_ratios: [0.5], input_dims: [5, 10], samples: 16384, scale_ratios: [0.02], scale_yaw_ratios: [0.0, 0.5],
                scale_axis_offsets: [0.5], cx_ratios: [30.0], scale_parameters: [focal, baseline]}

realdata:
  scales: [1, 2]
  max_features: 400
  mc_samples: 1024
  dense_stride_px: 4       # CI size: about 12 000 grid nodes at scale 1
  levels:
    scenes:
      skimage_motorcycle: {scale: 2}
      opencv_aloe: {scale: 4}   # ASSUMPTION: calibration as config.yaml's (the schema's defaults)
    stride_px: 3
    checkerboard_block_px: 24
    bootstrap_block_px: 24
    bootstrap_replicates: 50

report:
  runtime_batch_points: 20000
  chapter_pdf: true       # the compiled chapter is part of what CI checks (.ci/run installs pdflatex)

calibration_study:        # footnote 1 tested. ASSUMPTIONS: one-sigma parameter uncertainties of the order a stereo
                          # calibration reports (OpenCV's stdDeviationsIntrinsics; repeated calibrations' spread)
  sigma_focal_px: 0.5
  sigma_baseline_m: 0.0005
  sigma_cx_px: 0.5
  sigma_cy_px: 0.5
  sigma_yaw_deg: 0.005
  sigma_pitch_deg: 0.005
  matcher_sigma_px: 0.15  # used where the real-data rules are off
  rigs: 24               # per-rig study: rigs drawn, each kept for every point and sample
  rig_samples: 8192
  rig_depths_m: [5.0, 20.0, 80.0]

calibration_real:         # a real stereo calibration: OpenCV's 13 chessboard pairs (data/opencv_chessboard/README.md)
  square_m: 0.025         # ASSUMPTION: the square size is not in the images (scales b and the depths only)
  verdict_sigma_px: 0.3   # ASSUMPTION: a matcher's pixel sigma on this 640 x 480 rig
  bootstrap_replicates: 30
  verdict_methods: [linearised]
  verdict_samples: 65536
  verdict_ratios: 8
