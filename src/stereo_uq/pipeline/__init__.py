"""stereo_uq.pipeline.stages."""
