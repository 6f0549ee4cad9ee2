"""stereo_uq.geometry.calibration_files."""
