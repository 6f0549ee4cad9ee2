"""stereo_uq.cli."""
