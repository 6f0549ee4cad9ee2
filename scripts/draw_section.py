"""Rules `draw_JOB`: one job draws a chapter section's (or a few sections') figures and tables, one script after another.

Every figure and table keeps its own script (``scripts/figure_NAME.py``, ``scripts/table_NAME.py``), its own
log and its own outputs; this job runs those scripts in one process, so that they share one Python start-up
and one import of matplotlib, pandas and pyarrow, which were most of a one-figure job's time (issue 29). Each
script sees a ``snakemake`` object holding only its own inputs, outputs, params and log, exactly as a rule
of its own would give them, and runs under a fresh copy of matplotlib's settings, so that no script's style
reaches the next (the figures are pixel-identical to drawing each in a process of its own).

Inputs: each member's inputs, named ``MEMBER__KEY``, and its script (``scripts``). Outputs: each member's,
named ``MEMBER__KEY``. Params: ``members`` (name -> its own params), in drawing order.
"""

import runpy
from pathlib import Path
from types import SimpleNamespace

from stereo_uq.core.joblog import setup_logging


def member_view(member: str, inputs: dict, outputs: dict, params: dict, log: str) -> SimpleNamespace:
    """The ``snakemake`` object a member's script reads: its own inputs, outputs, params and log."""

    def own(named):
        prefix = f"{member}__"
        return SimpleNamespace(**{k[len(prefix):]: v for k, v in named.items() if k.startswith(prefix)})

    return SimpleNamespace(input=own(inputs), output=own(outputs), params=SimpleNamespace(**params), log=[log],
                           rule=member)


def main(members: dict, scripts: dict, inputs: dict, outputs: dict, logs: dict, log_path=None):
    """Run each member's script (``scripts[member]``) on its view of ``inputs``, ``outputs`` and its params
    (``members[member]``), logging to ``logs[member]``; stop at the first that fails."""
    import matplotlib

    for member, params in members.items():
        view = member_view(member, inputs, outputs, params, logs[member])
        with matplotlib.rc_context():
            runpy.run_path(str(scripts[member]), init_globals={"snakemake": view}, run_name=f"draw_{member}")
    log = setup_logging(log_path)
    log.info("drew %d members: %s", len(members), ", ".join(members))


if "snakemake" in globals():
    main(dict(snakemake.params.members), {Path(p).stem: p for p in snakemake.input.scripts},
         dict(snakemake.input.items()), dict(snakemake.output.items()), dict(snakemake.log.items()),
         log_path=snakemake.log.section)
