"""stereo_uq.realdata.stages."""
