"""Issue 37: a change of library code reruns exactly the jobs whose scripts run that code (Snakemake's params
trigger on each rule's ``code`` parameter, stereo_uq.core.sourcehash.code_sha256), and what depends on their
outputs; nothing upstream of it, nothing beside it."""

import re
import shutil

from workflow_helpers import ROOT, snakemake

from stereo_uq.core.sourcehash import import_closure, package_root

CI = ("--configfile", "config/ci.yaml")


def _rule_scripts():
    """rule -> the script names its ``code=code_of(...)`` parameter hashes (the draw rules: their inputs say)."""
    out = {}
    for f in (ROOT / "workflow" / "rules").glob("*.smk"):
        for name, body in re.findall(r"(?ms)^rule (\w+):\n(.*?)(?=^rule |\Z)", f.read_text()):
            m = re.search(r"code=code_of\(([^)]*)\)", body)
            if m and "*" not in m.group(1):
                out[name] = re.findall(r'"(\w+)"', m.group(1))
    return out


def _jobs(dry: str):
    """(rule, reason, input scripts) of each job of a dry run's output."""
    jobs = []
    for block in re.split(r"\n(?=(?:local)?rule \w+:)", dry):
        m = re.match(r"(?:local)?rule (\w+):", block)
        if m:
            reason = re.search(r"reason: ([^\n]*)", block)
            jobs.append((m.group(1), reason.group(1) if reason else "", re.findall(r"scripts/(\w+)\.py", block)))
    return jobs


def test_an_edited_propagator_reruns_the_jobs_that_run_it_and_what_depends_on_them_only(ci_run, tmp_path):
    project = tmp_path / "p"
    shutil.copytree(ci_run, project, symlinks=True)  # a finished run (metadata and mtimes kept)
    lib = tmp_path / "lib"
    shutil.copytree(package_root(), lib / "stereo_uq", ignore=shutil.ignore_patterns("__pycache__"))
    env = {"PYTHONPATH": str(lib)}  # the workflow and its hashes see the copy
    assert "Nothing to be done" in snakemake(project, "-n", *CI, env=env).stdout  # same code: same results
    edited = lib / "stereo_uq" / "propagation" / "propagators.py"
    edited.write_text(edited.read_text().replace("f(mu_x)", "f(mu_x) ", 1) + "\n# an edit\n")
    jobs = _jobs(snakemake(project, "-n", *CI, env=env).stdout)
    scripts = _rule_scripts()
    runs = lambda names: any(edited in import_closure(ROOT / "scripts" / f"{n}.py", lib / "stereo_uq")  # noqa: E731
                             for n in names)
    rules = {r for r, _, _ in jobs}
    assert {"metrics", "draw_depth", "chapter_results"} <= rules
    assert not rules & {"scenes", "provenance_config"}
    for rule, reason, inputs in jobs:
        names = scripts.get(rule) or [s for s in inputs if s != "draw_section"]
        if reason.startswith("Params have changed"):  # its code changed: it must run the edited module
            assert runs(names), (rule, names)
        elif rule != "all":
            assert reason.startswith("Input files updated by another job"), (rule, reason)
    # every rule of the run whose code runs the edited module is scheduled (Snakemake names one reason: a job
    # whose inputs are rerun too says that one)
    ran = {r for log in (project / ".snakemake" / "log").glob("*.log")
           for r in re.findall(r"^(?:local)?rule (\w+):", log.read_text(), re.M)}
    for rule, names in scripts.items():
        if rule in ran and runs(names):
            assert rule in rules, rule
