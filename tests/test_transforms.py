"""Spatial transforms: eqs. (11)–(12), the rotation convention and the angle-rate map."""

import numpy as np
import pytest

from elastokin.transforms import (
    rotation_vector_between,
    adjoint,
    adjoint_inverse,
    euler_rate_matrix,
    frame_along,
    rotation_angles,
    rotation_matrix,
    skew,
)


def _random_rotation(rng):
    return rotation_matrix(rng.uniform(-40, 40, 3))


def test_skew_is_the_cross_product(rng):
    p, q = rng.normal(size=(2, 3))
    np.testing.assert_allclose(skew(p) @ q, np.cross(p, q), atol=1e-15)


def test_adjoint_moves_a_rigid_displacement(rng):
    """Ad maps the displacement of a rigid body at frame m to the same body's displacement at n."""
    R, p = _random_rotation(rng), rng.normal(size=3)
    v_m, w_m = rng.normal(size=(2, 3))
    d_n = adjoint(R, p) @ np.r_[v_m, w_m]
    w_n = R @ w_m
    # the point at n's origin sits at -p from m's origin: v_n = v_m(in n) + w × (o_n − o_m)
    np.testing.assert_allclose(d_n[:3], R @ v_m + np.cross(w_n, -p), atol=1e-14)
    np.testing.assert_allclose(d_n[3:], w_n, atol=1e-15)


def test_adjoint_composition_and_inverse(rng):
    R_ab, p_ab = _random_rotation(rng), rng.normal(size=3)
    R_bc, p_bc = _random_rotation(rng), rng.normal(size=3)
    Ad_ac = adjoint(R_ab @ R_bc, p_ab + R_ab @ p_bc)
    np.testing.assert_allclose(adjoint(R_ab, p_ab) @ adjoint(R_bc, p_bc), Ad_ac, atol=1e-13)
    np.testing.assert_allclose(adjoint_inverse(Ad_ac) @ Ad_ac, np.eye(6), atol=1e-13)


def test_power_is_frame_independent(rng):
    Ad = adjoint(_random_rotation(rng), rng.normal(size=3))
    d_m, F_n = rng.normal(size=(2, 6))
    assert (Ad.T @ F_n) @ d_m == pytest.approx(F_n @ (Ad @ d_m), rel=1e-13)


def test_rotation_is_rz_ry_rx():
    a, b, c = np.radians([10.0, -20.0, 30.0])
    Rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    Ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    Rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    np.testing.assert_allclose(rotation_matrix([10.0, -20.0, 30.0]), Rz @ Ry @ Rx, atol=1e-15)
    np.testing.assert_allclose(rotation_angles(Rz @ Ry @ Rx), [10.0, -20.0, 30.0], atol=1e-12)


def test_rotation_batches_keep_their_shape(rng):
    angles = rng.uniform(-30, 30, (4, 5, 3))
    R = rotation_matrix(angles)
    assert R.shape == (4, 5, 3, 3)
    np.testing.assert_allclose(R[2, 3], rotation_matrix(angles[2, 3]), atol=0)
    np.testing.assert_allclose(rotation_angles(R), angles, atol=1e-12)


def test_euler_rate_matrix_against_finite_differences(rng):
    angles = rng.uniform(-30, 30, 3)
    E = euler_rate_matrix(angles)
    R = rotation_matrix(angles)
    h = 1e-6  # degrees
    for k in range(3):
        da = np.zeros(3)
        da[k] = h
        dR = (rotation_matrix(angles + da) - rotation_matrix(angles - da)) / (2 * np.radians(h))
        W = dR @ R.T  # skew(ω) per radian of angle k
        np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], E[:, k], atol=1e-8)


def test_frame_along_is_a_rotation_with_z_on_the_axis(rng):
    axes = rng.normal(size=(10, 3))
    R = frame_along(axes)
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)
    np.testing.assert_allclose(R[:, :, 2], axes / np.linalg.norm(axes, axis=1, keepdims=True), atol=1e-15)


def test_rotation_vector_between_is_the_log_of_the_relative_rotation(rng):
    # invariant: exp([w]x) R(b) = R(a), over the whole range of angles and for µrad misses; scipy's
    # Rotation is the independent reference (round-off: 1e-14 rad large, 1e-15 rad for 1e-6 rad misses)
    from scipy.spatial.transform import Rotation

    a = rng.uniform(-180.0, 180.0, (2000, 3))
    b = rng.uniform(-180.0, 180.0, (2000, 3))
    for reached in (a, b + rng.normal(0.0, 1e-4, b.shape)):
        w = rotation_vector_between(reached, b)
        assert np.linalg.norm(w, axis=-1).max() <= np.pi + 1e-12
        np.testing.assert_allclose(
            (Rotation.from_rotvec(w) * Rotation.from_euler("xyz", b, degrees=True)).as_matrix(),
            rotation_matrix(reached),
            atol=1e-13,
        )
    small = rotation_vector_between(b + [1e-6, 0.0, 0.0], b)
    np.testing.assert_allclose(np.linalg.norm(small, axis=-1), np.radians(1e-6), rtol=1e-6)
    assert np.isnan(rotation_vector_between([np.nan, 0.0, 0.0], [0.0, 0.0, 0.0])).all()
