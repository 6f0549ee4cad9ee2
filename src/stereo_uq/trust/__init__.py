"""Layer 8, trust: the shipped curves and their lookup, the curve study, in-memory sweeps, and the library half of
``advise``."""
