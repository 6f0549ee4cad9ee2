"""Layer 5, evaluation: metrics against Monte Carlo, sample diagnostics (coverage, Hellinger), trust thresholds."""
