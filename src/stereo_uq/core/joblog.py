"""Start-up of a pipeline job: its log (the rule's log file and stderr, with timestamps) and its context.

Every rule script calls :func:`setup_logging` first. It records where the job runs (host, SLURM job id)
and tunes the allocator for the job (:func:`stereo_uq.core.perf.tune_allocator`; no result changes).
"""

from __future__ import annotations

import logging
import os
import platform

from stereo_uq.core.perf import tune_allocator

__all__ = ["setup_logging"]

log = logging.getLogger("stereo_uq")


def setup_logging(path=None, level=logging.INFO) -> logging.Logger:
    """Log to ``path`` (the rule's log file) and stderr, with timestamps; tune the allocator
    (:func:`stereo_uq.core.perf.tune_allocator`) for the job."""
    handlers = [logging.StreamHandler()]
    if path:
        handlers.append(logging.FileHandler(path, mode="w"))
    logging.basicConfig(level=level, format="%(asctime)s %(levelname)s %(message)s", handlers=handlers, force=True)
    log.setLevel(level)  # a job logs at this level, whatever an earlier caller in the process set
    # matplotlib's font subsetting: a line per table, and a warning about the Computer Modern files' dates
    logging.getLogger("fontTools").setLevel(logging.ERROR)
    log.info("host %s, SLURM job %s, allocator tuned: %s", platform.node(), os.environ.get("SLURM_JOB_ID", "none"),
             tune_allocator())
    return log
