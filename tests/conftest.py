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
    """The whole workflow on the CI config, once per session, in a temporary copy of the project."""
    from workflow_helpers import make_project, snakemake

    project = make_project(tmp_path_factory.mktemp("ci") / "project")
    snakemake(project, "--cores", "2", "--configfile", "config/ci.yaml")
    return project
