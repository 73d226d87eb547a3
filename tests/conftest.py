import os

# One BLAS thread per test process, set before NumPy loads: `make test` runs one xdist worker per
# core, and OpenBLAS's own threads spin on the busy cores: at a load of 6 on the 2-core machine a
# fit's 240 x 42 SVD cost 35 ms of CPU instead of 0.7 ms, and the calibration, view and sweep
# test files 123 s instead of 68 s.  A setting in the environment wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import elastokin as ek  # noqa: E402

from . import references  # noqa: E402


def pytest_sessionstart(session):
    """With ``ELASTOKIN_REQUIRE_REFERENCES=1`` (CI) the run stops before its first test when a
    reference code is missing, naming each (tests/references.py)."""
    if references.required() and (lacking := references.missing()):
        pytest.exit(references.missing_message(lacking), returncode=pytest.ExitCode.USAGE_ERROR)


@pytest.fixture(scope="session")
def platform():
    return ek.load_platform("hou-6pss")


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def random_poses(rng, n, trans=6.0, rot=3.0):
    """Poses uniformly within ±trans mm and ±rot degrees."""
    return np.hstack([rng.uniform(-trans, trans, (n, 3)), rng.uniform(-rot, rot, (n, 3))])


def mirror_pose(poses):
    """Mirror about the base xz-plane: y → −y; rotations: rx → −rx, rz → −rz (axial vector)."""
    return np.asarray(poses) * np.array([1, -1, 1, -1, 1, -1])


#: Legs swap 1↔6, 2↔5, 3↔4 under the mirror; sliders along y (2, 5) change sign.
MIRROR_LEGS = [5, 4, 3, 2, 1, 0]
MIRROR_SIGN = np.array([1, -1, 1, 1, -1, 1])


def mirror_actuators(s):
    return np.asarray(s)[..., MIRROR_LEGS] * MIRROR_SIGN
