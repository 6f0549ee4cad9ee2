"""stereo_uq.groundtruth."""
