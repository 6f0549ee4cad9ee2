"""Layer 2, geometry: cameras, the rectified and two-view rigs, measurement models, calibration files, pixel noise
models and the declared estimand."""
