"""Layer 3, propagation: the Gaussian propagators, the method registry, the pipeline's methods on a rig, and the
augmented (calibrated) model."""
