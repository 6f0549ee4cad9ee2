"""stereo_uq.evaluation."""
