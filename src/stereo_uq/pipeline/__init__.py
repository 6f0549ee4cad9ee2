"""Layer 7, pipeline: the config plan and checks, Parquet store and table schemas, frames, scenes, and the stages
the rules call."""
