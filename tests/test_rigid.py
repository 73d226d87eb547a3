"""RigidModel: exact constant-length legs, closed-form inverse and Newton forward."""

import numpy as np
import pytest

import elastokin as ek

from .conftest import mirror_actuators, mirror_pose, random_poses


@pytest.fixture(scope="module")
def model(platform):
    return ek.RigidModel(platform)


def test_home_is_zero(model):
    np.testing.assert_allclose(model.inverse(np.zeros(6)), 0.0, atol=1e-12)
    np.testing.assert_allclose(model.forward(np.zeros(6)), 0.0, atol=1e-12)


def test_ik_fk_identity(model, rng):
    poses = random_poses(rng, 200)
    s = model.inverse(poses, check_limits=False)
    res = model.solve_forward(s, check_limits=False)
    assert res.ok.all() and res.converged.all()
    assert res.residual.max() <= 1e-10  # mm, the documented tolerance
    np.testing.assert_allclose(res.poses[:, :3], poses[:, :3], atol=1e-9)  # mm
    np.testing.assert_allclose(res.poses[:, 3:], poses[:, 3:], atol=1e-9)  # deg
    np.testing.assert_allclose(model.inverse(res.poses, check_limits=False), s, atol=1e-9)  # FK∘IK


def test_inverse_closes_every_leg(model, rng):
    poses = random_poses(rng, 50)
    s = model.inverse(poses, check_limits=False)
    np.testing.assert_allclose(model.leg_closure(poses, s), 0.0, atol=1e-11)


def test_pure_translation_along_a_rail_moves_that_slider_exactly(model):
    s = model.inverse([5.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(s[[0, 2, 3, 5]], 5.0, atol=1e-12)  # sliders 1, 3, 4, 6 run along x
    s = model.inverse([0, -4.0, 0, 0, 0, 0])
    np.testing.assert_allclose(s[[1, 4]], -4.0, atol=1e-12)  # sliders 2, 5 run along y


def test_mirror_symmetry(model, rng):
    poses = random_poses(rng, 20)
    ik = lambda q: model.inverse(q, check_limits=False)
    np.testing.assert_allclose(ik(mirror_pose(poses)), mirror_actuators(ik(poses)), atol=1e-10)


def test_closure_jacobian_against_finite_differences(model, rng):
    pose, s = random_poses(rng, 1), rng.uniform(-2, 2, (1, 6))
    J = model.closure_jacobian(pose, s)[0]
    h = 1e-6
    for k in range(6):
        dq = np.zeros((1, 6))
        dq[0, k] = h if k < 3 else np.degrees(h)
        fd = (model.leg_closure(pose + dq, s) - model.leg_closure(pose - dq, s))[0] / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, atol=1e-7)


def test_batch_equals_scalar_and_keeps_shape(model, rng):
    poses = random_poses(rng, 12).reshape(3, 4, 6)
    s = model.inverse(poses, check_limits=False)
    assert s.shape == (3, 4, 6)
    np.testing.assert_allclose(s[1, 2], model.inverse(poses[1, 2]), atol=0)
    q = model.forward(s, check_limits=False)
    assert q.shape == (3, 4, 6)
    np.testing.assert_allclose(q, poses, atol=1e-9)


def test_unreachable_pose_names_the_leg(model):
    pose = [0, 0, 30.0, 0, 0, 0]  # 30 mm up: 100 mm legs cannot stretch that far
    res = model.solve_inverse(pose)
    assert res.status == "unreachable" and "leg 1" in str(res.reason)
    with pytest.raises(ek.UnreachablePoseError, match=r"pose #0 \(0, 0, 30.*leg \d"):
        model.inverse(pose)


def test_stroke_limit(model):
    with pytest.raises(ek.LimitError, match="slider 1 .* stroke limit 12 mm"):
        model.inverse([13.0, 0, 0, 0, 0, 0])
    s = model.inverse([13.0, 0, 0, 0, 0, 0], check_limits=False)
    assert s[0] == pytest.approx(13.0)


def test_forward_reports_inputs_it_cannot_assemble(model):
    res = model.solve_forward([40.0, -40.0, 40.0, -40.0, 40.0, -40.0], check_limits=False)
    assert not res.ok
    assert res.status in ("not-converged", "singular")
    with pytest.raises(ek.ConvergenceError):
        model.forward([40.0, -40.0, 40.0, -40.0, 40.0, -40.0], check_limits=False)


def test_kernels_match_the_vectorised_equations(model, rng):
    """The numba kernels against the NumPy statement of the same equations (reference)."""
    from elastokin.models.rigid import _closure

    poses, s = random_poses(rng, 20), rng.uniform(-3, 3, (20, 6))
    J_ref = model.closure_jacobian(poses, s)
    f_ref = model.leg_closure(poses, s)
    f, J = np.empty(6), np.empty((6, 6))
    for k in range(20):
        _closure(poses[k], s[k], *model._geometry, f, J)
        np.testing.assert_allclose(f, f_ref[k], atol=1e-12)  # mm
        np.testing.assert_allclose(J, J_ref[k], atol=1e-12)


def test_inverse_fast_path_equals_full_solve(model, rng):
    poses = random_poses(rng, 30, trans=3.0, rot=1.5)
    np.testing.assert_array_equal(model.inverse(poses), model.solve_inverse(poses).actuators)


def test_rotation_kernel_matches_transforms(rng):
    from elastokin.models._kernels import rotation_from_angles
    from elastokin.transforms import rotation_matrix

    R = np.empty((3, 3))
    for angles in rng.uniform(-90, 90, (10, 3)):
        rotation_from_angles(angles, R)
        np.testing.assert_allclose(R, rotation_matrix(angles), atol=1e-15)


def test_forward_batch_on_threads_gives_the_single_thread_bits(model, rng, monkeypatch):
    import numba

    from elastokin.models.rigid import FORWARD_CHUNK

    s = model.inverse(random_poses(rng, 2 * FORWARD_CHUNK + 5, trans=3.0, rot=1.5))
    runs = []
    for threads in (1, 2):
        monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", threads)
        runs.append(model.forward(s))
    np.testing.assert_array_equal(runs[0], runs[1])
    np.testing.assert_allclose(model.inverse(runs[0]), s, atol=1e-9)  # mm: closed-form inverse


def test_status_strings_come_from_the_kernel_codes():
    from elastokin.models._status import NOT_CONVERGED, OK, SINGULAR, UNREACHABLE, status_from_codes

    got = status_from_codes(np.array([OK, NOT_CONVERGED, SINGULAR, UNREACHABLE]))
    assert list(got) == ["ok", "not-converged", "singular", "unreachable"]
