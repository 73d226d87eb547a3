"""NonlinearModel against Exudyn's geometrically exact (Simo–Reissner) beams, mesh-converged.

Issue 19's targets, on the Table II poses plus rotations (forward statics: the inputs are the
shear-free equilibrium inverse of each pose, the platform pose is compared):

* ``shear=True`` within 0.005 µm and 0.2 µrad of Exudyn at the physical shear stiffness;
* ``shear=False`` within the same of Exudyn's shear-stiffened extrapolation (Exudyn has no
  shear-free 3-D beam with torsion: κGA × 10 and × 100, extrapolated linearly in 1/factor).

Exudyn's two-node elements converge as h²: each reference is a refinement sequence
(:data:`MESHES` elements per flexure, the rod with 1/8 as many) with Richardson extrapolation,
``p* = (4 p(h/2) − p(h))/3``; the test asserts the h² rate (ratio of successive differences
4 ± 0.3) and that the extrapolated values of the last two meshes agree to a tenth of the
target, so the reference is converged well beyond the tolerance.  Exudyn's own residual is
checked at every solve (its solver stops on the Newton increment, shared/notes/exudyn-reference.md).

The default suite runs one pose per target; the full set is ``slow``.  Measured (loaded
2-core machine, 2026-12-20): at (0, 0, 0, 3, 3, 3) the raw 16/32/64/128-element Exudyn
poses are 0.0157/0.0039/0.00098/0.00024 µm and 1.22/0.30/0.076/0.019 µrad from
``shear=True`` (rate 4.0); the extrapolations from 64 and 128 elements are 1.8e-7 and 4.7e-8 µm,
1.4e-5 and 1.1e-6 µrad away.
"""

import math

import numpy as np
import pytest

import elastokin as ek
from elastokin.paper import TABLE2_POSES
from elastokin.transforms import rotation_matrix

from . import references

references.need("exudyn")

from .exudyn_platform import solve_forward  # noqa: E402  (needs exudyn)

UM = 1e3  # mm → µm
#: Issue 19's targets: µm and µrad.
TARGET_POSITION = 0.005
TARGET_ROTATION = 0.2
#: Elements per flexure of the refinement sequence (rod: 1/8 as many, at least 1).
MESHES = (16, 32, 64)
#: Exudyn's residual at the returned state, N (N·mm): ≤ 1e-5 N against a leg's lateral stiffness
#: of ≈ 35 N/mm is ≤ 0.3 nm.  Measured ≤ 5e-6 (κGA × 100), ≤ 5e-8 at the physical κGA.
RESIDUAL = 1e-5
ROTATION_POSES = np.array(
    [
        [0.0, 0.0, 0.0, 3.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 3.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 3.0],
        [2.0, -3.0, 1.0, -2.0, 1.5, 2.5],
    ]
)
ALL_POSES = np.r_[TABLE2_POSES, ROTATION_POSES]


def pose_difference(a, b):
    """Max position difference (µm) and rotation angle between two poses (µrad)."""
    dR = rotation_matrix(a[3:]) @ rotation_matrix(b[3:]).T
    # |vee(skew(dR))| = sin(angle): accurate for small angles (acos of the trace is not: 2e-8 rad)
    angle = math.asin(min(1.0, 0.5 * np.linalg.norm([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]])))
    return np.abs(a[:3] - b[:3]).max() * UM, angle * 1e6


def converged(platform, s, shear_factor=1.0, meshes=MESHES):
    """Exudyn's pose refined over ``meshes`` and Richardson-extrapolated (h²).

    Returns the extrapolation from the finest pair, that from the pair before (its change is
    the extrapolation's error estimate) and the convergence rate of the raw poses.
    """
    raw = []
    for n in meshes:
        sol = solve_forward(platform, s, elements=(n, max(1, n // 8), n), shear_factor=shear_factor)
        assert sol.residual < RESIDUAL, f"Exudyn stopped at a residual of {sol.residual:g} ({n} elements)"
        raw.append(sol.pose)
    steps = [pose_difference(raw[k], raw[k + 1])[0] for k in range(len(raw) - 1)]
    rate = steps[-2] / steps[-1]
    ext = [(4 * raw[k + 1] - raw[k]) / 3 for k in range(len(raw) - 1)]
    return ext[-1], ext[-2], rate


def check_shear_true(platform, model_plain, model_shear, pose):
    s = model_plain.inverse(pose)
    ref, previous, rate = converged(platform, s)
    assert 3.7 < rate < 4.3  # two-node elements: h²
    est = pose_difference(ref, previous)
    assert est[0] < 0.1 * TARGET_POSITION and est[1] < 0.1 * TARGET_ROTATION
    dpos, drot = pose_difference(model_shear.forward(s), ref)
    assert dpos < TARGET_POSITION and drot < TARGET_ROTATION, (pose, dpos, drot)
    return dpos, drot


def check_shear_false(platform, model_plain, pose):
    """Exudyn's κGA × 10 and × 100, each mesh-extrapolated, then extrapolated linearly in 1/factor."""
    s = model_plain.inverse(pose)
    p10, _, rate10 = converged(platform, s, 10.0)
    p100, prev100, rate100 = converged(platform, s, 100.0)
    assert 3.7 < rate10 < 4.3 and 3.7 < rate100 < 4.3
    shear_free = p100 + (p100 - p10) / 9.0  # p(1/f) linear in 1/f: value at 1/f = 0
    dpos, drot = pose_difference(pose, shear_free)
    assert dpos < TARGET_POSITION and drot < TARGET_ROTATION, (pose, dpos, drot)
    return dpos, drot


@pytest.fixture(scope="module")
def models(platform):
    return ek.NonlinearModel(platform), ek.NonlinearModel(platform, shear=True)


def test_shear_true_matches_converged_exudyn(platform, models):
    check_shear_true(platform, *models, np.array([0.0, 0.0, 0.0, 3.0, 3.0, 3.0]))


def test_shear_false_matches_exudyns_shear_free_extrapolation(platform, models):
    check_shear_false(platform, models[0], np.array([6.0, 0.0, 0.0, 0.0, 0.0, 0.0]))


@pytest.mark.slow
@pytest.mark.parametrize("pose", ALL_POSES.tolist())
def test_all_poses_against_exudyn(platform, models, pose):
    pose = np.array(pose)
    t = check_shear_true(platform, *models, pose)
    f = check_shear_false(platform, models[0], pose)
    print(f"pose {pose}: shear=True {t[0]:.2e} µm {t[1]:.2e} µrad; shear=False {f[0]:.2e} µm {f[1]:.2e} µrad")
