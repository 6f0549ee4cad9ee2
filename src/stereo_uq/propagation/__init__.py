"""stereo_uq.propagation."""
