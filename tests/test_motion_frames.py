"""Frames and pivot point: the composition formula, round trips, and the pivot's lever arm."""

import numpy as np
import pytest

import elastokin as ek
from elastokin.motion import Frames, Transform
from elastokin.transforms import rotation_matrix

from .conftest import random_poses

# rotation angles through scipy's Euler conversion round off at ~1e-14 deg; lengths ~100 mm
ATOL = 1e-11


def test_transform_algebra(rng):
    a, b = Transform.from_pose(random_poses(rng, 5)), Transform.from_pose(random_poses(rng, 5))
    ab = a @ b
    p = rng.normal(size=(5, 3))
    np.testing.assert_allclose(ab.apply(p), a.apply(b.apply(p)), atol=1e-12)
    np.testing.assert_allclose((a @ a.inv()).rotation, np.broadcast_to(np.eye(3), (5, 3, 3)), atol=1e-14)
    np.testing.assert_allclose(Transform.from_pose(a.as_pose()).rotation, a.rotation, atol=1e-14)


def test_transform_rejects_non_rotation():
    with pytest.raises(ek.ConfigError, match="proper rotation"):
        Transform(rotation=np.diag([1.0, 1.0, -1.0]))


def test_default_frames_are_the_platform_convention(rng):
    q = random_poses(rng, 20)
    f = Frames()
    assert f.is_default
    assert np.array_equal(f.to_platform(q), q) and np.array_equal(f.from_platform(q), q)
    np.testing.assert_array_equal(f.reference(), np.zeros(6))


def test_composition_formula(rng):
    """T_H_P = T_H_W · T_W_C(u) · T_P_C⁻¹ with T_P_C = T_P_T · [I, pivot], written out with matrices."""
    work, tool, pivot = [1.0, -2.0, 3.0, 5.0, -4.0, 10.0], [0.5, 0.2, 12.0, 0.0, 20.0, 45.0], [1.0, 2.0, -3.0]
    f = Frames(work=Transform.from_pose(work), tool=Transform.from_pose(tool), pivot=pivot)
    u = random_poses(rng, 7)

    def hom(pose):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = rotation_matrix(pose[3:]), pose[:3]
        return T

    T_P_C = hom(np.array(tool)) @ hom(np.r_[pivot, 0, 0, 0])
    for k in range(len(u)):
        T_H_P = hom(np.array(work)) @ hom(u[k]) @ np.linalg.inv(T_P_C)
        q = f.to_platform(u[k])
        np.testing.assert_allclose(q[:3], T_H_P[:3, 3], atol=ATOL)
        np.testing.assert_allclose(rotation_matrix(q[3:]), T_H_P[:3, :3], atol=1e-13)
    np.testing.assert_allclose(f.from_platform(f.to_platform(u)), u, atol=ATOL)


def test_pure_translation_is_independent_of_pivot(platform, rng):
    model = ek.RigidModel(platform)
    d = np.r_[rng.uniform(-5, 5, 3), 0, 0, 0]
    at_p = model.inverse(Frames().to_platform(d))
    for pivot in ([0, 0, 30.0], [10.0, -5.0, 2.0]):
        f = Frames(pivot=pivot)
        s = model.inverse(f.to_platform(f.reference() + d))
        np.testing.assert_allclose(s, at_p, atol=1e-11)


@pytest.mark.parametrize("pivot", [[0.0, 0.0, 30.0], [8.0, -3.0, 5.0]])
def test_rotation_about_pivot_has_the_lever_arm(platform, pivot):
    """A rotation R about pivot c moves P by (I − R) c (pivot at rest), so the inputs differ accordingly."""
    model = ek.RigidModel(platform)
    angles = np.array([1.5, -2.0, 3.0])
    c = np.array(pivot)
    f = Frames(pivot=pivot)
    q = f.to_platform(f.reference() + np.r_[0, 0, 0, angles])
    lever = c - rotation_matrix(angles) @ c
    np.testing.assert_allclose(q, np.r_[lever, angles], atol=ATOL)
    s_pivot = model.inverse(q)
    s_p = model.inverse(np.r_[0, 0, 0, angles])
    np.testing.assert_allclose(s_pivot, model.inverse(np.r_[lever, angles]), atol=1e-10)
    assert np.abs(s_pivot - s_p).max() > 0.1  # a real difference, mm
    # the pivot point itself has not moved
    np.testing.assert_allclose(ek.Transform.from_pose(q).apply(c), c, atol=ATOL)


def test_zeroed_frames_read_zero_at_home_and_rotate_about_the_pivot():
    c = [0.0, 0.0, 25.0]
    f = Frames(pivot=c).zeroed()
    np.testing.assert_allclose(f.reference(), np.zeros(6), atol=1e-14)
    angles = np.array([0.0, 4.0, 0.0])
    q = f.to_platform(np.r_[0, 0, 0, angles])
    np.testing.assert_allclose(q[:3], np.array(c) - rotation_matrix(angles) @ c, atol=ATOL)
    # translations in zeroed frames are displacements of the pivot
    np.testing.assert_allclose(f.to_platform([1, 2, 3, 0, 0, 0]), [1, 2, 3, 0, 0, 0], atol=ATOL)


def test_changing_the_pivot_never_moves_the_platform(rng):
    q = random_poses(rng, 10)
    f1, f2 = Frames(pivot=[0, 0, 10.0]), Frames(pivot=[5.0, 0, 0])
    u1, u2 = f1.from_platform(q), f2.from_platform(q)
    assert np.abs(u1 - u2).max() > 1e-3  # the same state reads differently ...
    np.testing.assert_allclose(f2.to_platform(u2), q, atol=ATOL)  # ... and is the same state
    np.testing.assert_allclose(f1.with_pivot([5.0, 0, 0]).to_platform(u2), q, atol=ATOL)


def test_tool_frame_axes_orient_the_command(rng):
    """With a tool rotated 90° about z, the command's orientation is the tool's: rz reads 90 at home."""
    f = Frames(tool=Transform.from_pose([0, 0, 10.0, 0, 0, 90.0]))
    np.testing.assert_allclose(f.reference(), [0, 0, 10.0, 0, 0, 90.0], atol=ATOL)
    u = random_poses(rng, 5)
    np.testing.assert_allclose(f.from_platform(f.to_platform(u)), u, atol=ATOL)


def test_batch_equals_scalar(rng):
    f = Frames(work=Transform.from_pose([1, 0, 0, 0, 0, 5.0]), pivot=[0, 0, 12.0])
    u = random_poses(rng, 12).reshape(3, 4, 6)
    batch = f.to_platform(u)
    assert batch.shape == (3, 4, 6)
    np.testing.assert_allclose(batch[1, 2], f.to_platform(u[1, 2]), atol=1e-15)


def test_bad_frames_are_rejected():
    with pytest.raises(ek.ConfigError, match="pivot"):
        Frames(pivot=[1, 2])
    with pytest.raises(ek.ConfigError, match="shape"):
        Frames().to_platform([1, 2, 3])
