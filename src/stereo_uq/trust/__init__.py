"""stereo_uq.trust."""
