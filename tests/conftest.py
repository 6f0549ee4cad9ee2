import fcntl
import os
import shutil

import numpy as np
import pytest
from testdata import KITTI

from stereo_uq.geometry.rectified import RectifiedStereo


@pytest.fixture
def stereo():
    return RectifiedStereo(**KITTI)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def ci_run(tmp_path_factory):
    """The whole workflow on the CI config, once per test run, in a temporary copy of the project.

    Under pytest-xdist (``-n 2``) the workers share one run: the first to need it makes it under a lock in
    the run's common temporary folder, the others wait for it and read the same files (tests that edit a
    run copy it first)."""
    import shutil as _shutil

    from workflow_helpers import make_project, snakemake

    if _shutil.which("pdflatex") is None and not os.environ.get("CI"):  # config/ci.yaml compiles the chapter
        pytest.skip("pdflatex is not installed (config/ci.yaml sets report.chapter_pdf; .ci/run installs TeX Live)")
    base = tmp_path_factory.getbasetemp()
    shared = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "ci-run"
    shared.mkdir(exist_ok=True)
    project, done = shared / "project", shared / "done"
    with open(shared / "lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            if project.exists():
                shutil.rmtree(project)  # what a worker that failed left behind
            make_project(project)
            snakemake(project, "--cores", "2", "--configfile", "config/ci.yaml")
            done.write_text("complete\n")
    return project


def pytest_collection_modifyitems(config, items):
    """One test that needs the shared CI run first: under pytest-xdist its worker then makes the run (minutes, not all
    of both cores) while the other works through the fast tests, instead of both meeting it at the end, where one
    waits for it; the order is otherwise the collection's."""
    first = next((i for i, item in enumerate(items) if "ci_run" in getattr(item, "fixturenames", ())), None)
    if first:
        items.insert(0, items.pop(first))
