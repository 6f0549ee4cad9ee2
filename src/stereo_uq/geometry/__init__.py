"""stereo_uq.geometry."""
