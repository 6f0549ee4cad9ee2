import numpy as np
import pytest

from stereo_uq.geometry.rectified import RectifiedStereo

KITTI = dict(focal_px=718.856, baseline_m=0.5372, cx=607.1928, cy=185.2157)


@pytest.fixture
def stereo():
    return RectifiedStereo(**KITTI)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def random_points(rng, n, zmin=2.0, zmax=60.0):
    Z = rng.uniform(zmin, zmax, n)
    X = rng.uniform(-0.3, 0.3, n) * Z
    Y = rng.uniform(-0.1, 0.1, n) * Z
    return np.column_stack([X, Y, Z])


@pytest.fixture(scope="session")
def ci_run(tmp_path_factory):
    """The whole workflow on the CI config, once per session, in a temporary copy of the project."""
    from workflow_helpers import make_project, snakemake

    project = make_project(tmp_path_factory.mktemp("ci") / "project")
    snakemake(project, "--cores", "2", "--configfile", "config/ci.yaml")
    return project
