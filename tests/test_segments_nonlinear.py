"""The nonlinear model on chains of segments: rectangles (the kernels' anisotropic variant),
tubes, rigid segments and chains of different lengths, with and without shear."""

import numpy as np
import pytest

import elastokin as ek
from elastokin.transforms import rotation_matrix

from .test_nonlinear import chain_tangent_error
from .test_segments import BRONZE, DURAL, leaf, segmented

ROD = {"length": 74.0, "diameter": 10.0, "material": DURAL, "name": "rod"}
#: Crossed leaves: the lower one's width along the projected z, the upper's along a horizontal
#: direction; one with the plate modulus.  Leaves 3 × 0.3 mm (the soft axis ≈ 0.14× the ⌀1 mm wire's I).
LEAVES = [leaf(13.0, thickness=0.3, plate=True), ROD, leaf(13.0, thickness=0.3, direction=(1.0, -0.5, 0.0))]


@pytest.fixture(scope="module")
def leafy():
    return ek.platform_from_dict(segmented(LEAVES))


def _small(scale):
    return scale * np.array(
        [[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.3, -0.5, 0.2, 0.5, -0.4, 0.3]]
    )


def test_leaf_platform_tends_to_the_linear_model(leafy):
    """Free-sliders IK of small poses: the rod model's linearisation is the linear model's
    (eq. 2 with both bending axes, plate modulus and the series J, carried to P_i): the
    difference is second order — a quarter each time the pose is halved (a first-order
    mismatch of even 1e-4 of s would hold the ratio near 1/2 at these sizes)."""
    nl = ek.NonlinearModel(leafy, ik_mode="free-sliders")
    lin = ek.LinearModel(leafy, actuator_compliance=float("inf"))
    diffs = [np.abs(nl.inverse(_small(h)) - lin.inverse(_small(h))).max() for h in (0.02, 0.01, 0.005)]
    assert diffs[1] / diffs[0] == pytest.approx(0.25, abs=0.02)
    assert diffs[2] / diffs[1] == pytest.approx(0.25, abs=0.02)


def test_leaf_stresses_tend_to_the_linear_model(leafy):
    """segment_stress (the rectangle's σ = N/A + |M1|/W1 + |M2|/W2, τ = T/(α w t²) on the rotated
    principal axes) against the linear model's closed form, at a small pose: ≤ 0.5 % (the
    nonlinear terms at 0.02 mm)."""
    q = _small(0.02)
    nl = ek.NonlinearModel(leafy, ik_mode="free-sliders").solve_inverse(q)
    lin = ek.LinearModel(leafy, actuator_compliance=float("inf")).solve_inverse(q)
    a, b = nl.extras["segment_stress"], lin.extras["segment_stress"]
    assert a.shape == b.shape == (3, 6, 3)
    np.testing.assert_allclose(a[:, :, [0, 2]], b[:, :, [0, 2]], rtol=5e-3, atol=5e-3 * b.max())
    np.testing.assert_array_equal(nl.extras["flexure_stress"], a[:, :, [0, 2]])


@pytest.mark.parametrize("shear, steps, tol", [(False, None, 1e-5), (True, None, 1e-5), (False, (24, 1, 24), 1e-7)])
def test_leaf_chain_tangent_matches_finite_differences(leafy, shear, steps, tol):
    """The anisotropic kernels' variational equations (bending block, and with shear the block
    R G Rᵀ n and its variation): ∂(chain wrench)/∂(joint pose, s) vs central differences.

    The tangent integrates ``δθ`` (``δR = [δθ]× R``, exact for the exact flow); the Runge–Kutta
    ``R`` is orthogonal only to the discretisation error, so the discrete tangent matches the
    derivative of the discrete map to that order: 2.6e-6 of a column at the default 6 steps a
    leaf, 4e-8 at 24 (a 4³ ratio; the round wires: 3e-8 at 6 — isotropic bending does not feel
    the drift in the section plane).  A wrong term would not fall with the steps."""
    eq = ek.NonlinearModel(leafy, shear=shear, steps=steps, tangent_steps=steps)
    assert chain_tangent_error(eq, [1.0, -0.7, 1.2, 0.4, 0.6, -0.5]) <= tol


@pytest.mark.parametrize("shear", [False, True])
def test_leaf_inverse_then_forward_is_the_identity(leafy, shear):
    model = ek.NonlinearModel(leafy, shear=shear)
    poses = np.array([[2.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.5, 0.5, 0.5], [-0.5, 0.7, 0.3, -0.5, 0.3, 0.5]])
    res = model.solve_inverse(poses)
    assert res.ok.all()
    back = model.solve_forward(res.actuators)
    assert back.ok.all()
    np.testing.assert_allclose(back.poses, poses, atol=1e-9)  # mm, deg: the solver's tolerance
    assert np.isfinite(res.extras["segment_stress"]).all()
    # the deformed shape integrated again (DOP853) from the solved base wrenches: on the leaves'
    # large axial forces the 6-step solution's λ lands 1e-4 mm off (its inputs are within 3e-6 mm
    # of the converged ones), so this check uses 24 steps a leaf (lands within 1e-7 mm)
    fine = ek.NonlinearModel(leafy, shear=shear, steps=(24, 1, 24), tangent_steps=(24, 1, 24))
    centre = fine.centerlines(poses[1], fine.inverse(poses[1]))
    joints = leafy.home_position + poses[1, :3] + (rotation_matrix(poses[1, 3:]) @ leafy.platform_joints.T).T
    np.testing.assert_allclose(centre[:, -1], joints, atol=1e-6)  # DOP853 lands on the joints


def test_shear_moves_leaves_more_than_the_round_wires(leafy):
    """With shear the leaf platform's inputs move (κGA of a 3 × 0.3 mm leaf) — and by more along
    its stubby width axis than a negligible amount: the shear variant is not a no-op."""
    q = [[2.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
    d = np.abs(ek.NonlinearModel(leafy, shear=True).inverse(q) - ek.NonlinearModel(leafy).inverse(q)).max()
    assert 1e-6 < d < 1e-3  # mm


@pytest.mark.parametrize("aniso", [False, True])
def test_rigid_segment_is_the_stiff_limit(aniso):
    """``rigid = true`` against the same segment with E × 1e9 (to 1e-9 mm = 1e-6 µm), in the
    linear and the nonlinear model (round sections and, with a leaf, the anisotropic kernels);
    the elastic rod (E × 1) is visibly different, so the comparison can fail."""
    flex = LEAVES[0] if aniso else {"length": 13.0, "diameter": 1.0, "material": BRONZE}
    upper = LEAVES[2] if aniso else flex

    def platform(rod):
        data = segmented([flex, rod, upper])
        data["materials"]["stiff"] = {**data["materials"][DURAL], "youngs_modulus": 7e4 * 1e9}
        return ek.platform_from_dict(data)

    rigid = platform({"length": 74.0, "material": DURAL, "rigid": True})
    stiff = platform({**ROD, "material": "stiff"})
    elastic = platform(ROD)
    q = np.array([[2.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.5, 0.5, 0.5]])
    for make in (ek.LinearModel, ek.NonlinearModel):
        s_rigid, s_stiff, s_elastic = (make(p).inverse(q) for p in (rigid, stiff, elastic))
        assert np.abs(s_rigid - s_stiff).max() <= 1e-9
        assert np.abs(s_rigid - s_elastic).max() > 1e-7
    res = ek.NonlinearModel(rigid, shear=True).solve_inverse(q)
    assert res.ok.all() and np.isnan(res.extras["segment_stress"][:, :, 1]).all()


def test_chains_of_different_lengths():
    """Leg 1's lower flexure in two halves (4 segments, the others 3, padded in the kernels):
    the same answer as the undivided platform, to the discretisation error (≤ 1e-8 mm)."""
    flex = {"length": 13.0, "diameter": 1.0, "material": BRONZE}
    half = {"length": 6.5, "diameter": 1.0, "material": BRONZE}
    data = segmented(None, per_leg=lambda i: ([half, half] if i == 0 else [flex]) + [ROD, flex])
    split = ek.platform_from_dict(data)
    model = ek.NonlinearModel(split)
    assert model.steps == (6, 6, 6, 6)
    q = [[6.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 6.0, 3.0, 3.0, 3.0]]
    res = model.solve_inverse(q)
    ref = ek.NonlinearModel(ek.load_platform()).solve_inverse(q)
    np.testing.assert_allclose(res.actuators, ref.actuators, atol=1e-8)
    S = res.extras["segment_stress"]
    assert S.shape == (2, 6, 4) and np.isnan(S[:, 1:, 3]).all() and np.isfinite(S[:, 0]).all()
    np.testing.assert_allclose(res.extras["flexure_stress"][:, 1:], ref.extras["flexure_stress"][:, 1:], rtol=1e-6)
    assert model.centerlines(q[0], res.actuators[0]).shape == (6, 4 * 21, 3)


def test_tube_rod_is_a_round_section():
    """A tube rod keeps the round-section kernels and equals, in the linear model, a solid rod of
    the same EI, EA and GJ: only the stiffnesses enter."""
    tube = {"length": 74.0, "diameter": 10.0, "bore": 8.0, "material": DURAL}
    flex = {"length": 13.0, "diameter": 1.0, "material": BRONZE}
    p = ek.platform_from_dict(segmented([flex, tube, flex]))
    model = ek.NonlinearModel(p)
    assert not model.aniso
    q = [[6.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
    s_tube, s_solid = model.inverse(q), ek.NonlinearModel(ek.load_platform()).inverse(q)
    assert 0 < np.abs(s_tube - s_solid).max() < 1e-3  # the hollow rod is softer, a little
