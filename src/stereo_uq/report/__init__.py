"""stereo_uq.report."""
