"""Layer 9, command line: ``stereo-uq`` / ``python -m stereo_uq`` with ``advise`` and ``noise``."""
