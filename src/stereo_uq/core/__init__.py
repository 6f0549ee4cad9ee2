"""stereo_uq.core."""
