"""LinearModel: the paper's eqs. (1)–(24), reproduced, and its invariants."""

import math

import numpy as np
import pytest

import elastokin as ek
from elastokin import paper
from elastokin.models.linear import chain_compliance, joint_adjoints
from elastokin.transforms import adjoint, frame_along

from .conftest import mirror_actuators, mirror_pose, random_poses


@pytest.fixture(scope="module")
def model(platform):
    return ek.LinearModel(platform)


@pytest.fixture(scope="module")
def free(platform):
    return ek.LinearModel(platform, actuator_compliance=math.inf)


def test_table_two_elastokinematic_column(model):
    """Our LinearModel against the paper's printed elastokinematic column (4 decimals, ±0.05 µm).

    Tolerance 0.2 µm: the joint layout is fitted (scripts/fit_hou_geometry.py) to both columns
    at once, with this c_s; see the finding below for why an exact match is impossible.
    """
    s = model.inverse(paper.TABLE2_POSES)
    err_um = 1e3 * np.abs(s - paper.TABLE2_ELASTOKINEMATIC)
    assert err_um.max() <= 0.2, err_um.round(3)


def test_table_two_fea_column_with_free_sliders(free):
    """c_s = ∞ (free sliders) against the paper's small-deflection FEA column, within 0.1 µm."""
    s = free.inverse(paper.TABLE2_POSES)
    err_um = 1e3 * np.abs(s - paper.TABLE2_FEA)
    assert err_um.max() <= 0.1, err_um.round(3)


def test_no_single_actuator_compliance_rounds_like_table_two(free):
    """Finding: Table II's rounding pattern is reachable by no single c_s, on any geometry like ours.

    For a translation along a slider's own rail the free-slider input is exactly the translation,
    and a finite c_s scales it by g_i = c_s k_i / (1 + c_s k_i), k_i the chain's stiffness along
    the rail at P_i, so the printed input is 6 − 6 / (1 + c_s k_i) mm.  Table II prints 5.9999 for
    slider 2 at y = 6 mm (needs c_s k_2 ≤ 1.2e5) but 6 for slider 3 at x = 6 mm (needs
    c_s k_3 > 1.2e5): impossible when k_2 > k_3, which is what the legs' inclinations give
    (k_2 ≈ 1654 N/mm, k_3 ≈ 1384 N/mm).  Hence the 0.2 µm tolerance rather than exact rounding.
    """
    k = free.rail_stiffness  # N/mm
    assert k[1] > k[2]
    for c_s in np.geomspace(1.0, 1e6, 20001):
        printed = np.round(6.0 - 6.0 / (1.0 + c_s * k), 4)
        assert not (printed[1] == 5.9999 and printed[2] == 6.0)


def test_infinite_compliance_is_the_exact_limit(platform, free):
    """math.inf gives the limit without overflow: compare with a very large c_s."""
    big = ek.LinearModel(platform, actuator_compliance=1e12)
    np.testing.assert_allclose(big.jacobian, free.jacobian, rtol=1e-9, atol=1e-12)
    assert np.all(np.isfinite(free.jacobian))


def test_closed_form_equals_the_papers_matrix_chain(platform):
    """Eqs. (19)–(24) literally: K_i = (C_chain + Ad_s C_s Ad_sᵀ)⁻¹, d_s = C_s Ad_sᵀ K_i Ad d_P."""
    c_s = 150.25
    m = ek.LinearModel(platform, actuator_compliance=c_s)
    C = chain_compliance(platform)
    Ad_P = joint_adjoints(platform)
    for i in range(6):
        # slider frame s_i: z along the rail, anywhere (only its translation is compliant)
        R_s = frame_along(platform.directions[i])
        Ad_s = adjoint(R_s, platform.base_joints[i] - platform.upper_joints_home[i])
        C_s = np.zeros((6, 6))
        C_s[2, 2] = c_s
        K_i = np.linalg.inv(C[i] + Ad_s @ C_s @ Ad_s.T)  # eq. (21)
        row = (C_s @ Ad_s.T @ K_i @ Ad_P[i])[2]  # eq. (24), the rail component
        np.testing.assert_allclose(m.jacobian[i], row, rtol=1e-9, atol=1e-12)


def test_superposition(model, rng):
    a, b = random_poses(rng, 2)
    ik = lambda q: model.inverse(q, check_limits=False)  # superposition holds beyond the stroke too
    np.testing.assert_allclose(ik(2 * a - 3 * b), 2 * ik(a) - 3 * ik(b), atol=1e-11)


def test_ik_fk_identity(model, rng):
    poses = random_poses(rng, 100)
    np.testing.assert_allclose(
        model.forward(model.inverse(poses, check_limits=False), check_limits=False), poses, atol=1e-10
    )


def test_mirror_symmetry(model, rng):
    poses = random_poses(rng, 10)
    ik = lambda q: model.inverse(q, check_limits=False)
    np.testing.assert_allclose(ik(mirror_pose(poses)), mirror_actuators(ik(poses)), atol=1e-11)


def test_pure_translation_along_a_rail_moves_that_slider_exactly(free):
    np.testing.assert_allclose(free.inverse([3.0, 0, 0, 0, 0, 0])[[0, 2, 3, 5]], 3.0, atol=1e-12)
    np.testing.assert_allclose(free.inverse([0, 2.0, 0, 0, 0, 0])[[1, 4]], 2.0, atol=1e-12)


def test_tends_to_the_rigid_linearisation_as_flexures_lose_bending_stiffness(platform):
    """Thinner flexures (bending ∝ d⁴, axial ∝ d²) make ideal spherical joints: s → n·v_Pi / n·e."""
    rigid = ek.RigidModel(platform)
    # rigid linearisation at home, by central differences of the exact rigid inverse
    h = 1e-5
    J_rigid = np.column_stack(
        [(rigid.inverse(np.eye(6)[k] * h) - rigid.inverse(-np.eye(6)[k] * h)) / (2 * h) for k in range(6)]
    )
    J_rigid[:, 3:] *= 180.0 / np.pi  # per rad, like LinearModel.jacobian
    errors = []
    diameters = [1.0, 0.3, 0.1, 0.03]
    for d in diameters:
        legs = tuple(
            leg.__class__(
                **{
                    **leg.__dict__,
                    "lower_flexure": leg.lower_flexure.__class__(
                        leg.lower_flexure.length, d, leg.lower_flexure.material
                    ),
                    "upper_flexure": leg.upper_flexure.__class__(
                        leg.upper_flexure.length, d, leg.upper_flexure.material
                    ),
                }
            )
            for leg in platform.legs
        )
        thin = ek.LinearModel(platform.replace(legs=legs), actuator_compliance=math.inf)
        errors.append(np.abs(thin.jacobian - J_rigid).max())
    slope = np.polyfit(np.log(diameters), np.log(errors), 1)[0]
    assert errors[-1] < 1e-5 and slope == pytest.approx(2.0, abs=0.3)  # error ∝ d²


def test_batch_equals_scalar(model, rng):
    poses = random_poses(rng, 6).reshape(2, 3, 6)
    s = model.inverse(poses, check_limits=False)
    assert s.shape == (2, 3, 6)
    np.testing.assert_allclose(s[1, 0], model.inverse(poses[1, 0], check_limits=False), rtol=1e-15, atol=1e-15)
    assert model.inverse(poses[0, 0], check_limits=False).shape == (6,)


def test_stroke_limit(model):
    with pytest.raises(ek.LimitError, match="slider 1"):
        model.inverse([0, 0, 10.0, 0, 0, 0])  # s1 ≈ -13.6 mm, beyond -12


def test_rejects_nonphysical_compliance(platform):
    with pytest.raises(ValueError, match="positive"):
        ek.LinearModel(platform, actuator_compliance=0.0)


def test_stiffness(model, platform):
    k = model.stiffness()
    K = k.platform
    np.testing.assert_allclose(K, K.T, rtol=1e-9, atol=1e-9 * np.abs(K).max())
    assert np.all(np.linalg.eigvalsh(K) > 0)
    # a straight leg's axial stiffness is three axial springs in series, 1 / Σ l/(EA)
    legs = platform.legs[0]
    series = 1.0 / sum(s.length / (s.material.youngs_modulus * s.section.area) for s in legs.segments)
    np.testing.assert_allclose(k.leg_axial, series, rtol=1e-9)
    # lateral: the leg is a clamped-clamped chain; it is orders of magnitude softer than axial
    assert np.all(k.leg_lateral < 1e-3 * k.leg_axial)
    # mirror symmetry of the stiffness: M K M with M = diag(1,-1,1,-1,1,-1)
    M = np.diag([1, -1, 1, -1, 1, -1.0])
    np.testing.assert_allclose(M @ K @ M, K, atol=1e-8 * np.abs(K).max())


def test_fast_path_equals_the_full_solve(model, rng):
    poses = random_poses(rng, 50, trans=3.0, rot=1.0)
    np.testing.assert_array_equal(model.inverse(poses), model.solve_inverse(poses).actuators)
    s = model.inverse(poses)
    np.testing.assert_array_equal(model.forward(s), model.solve_forward(s).poses)


def test_non_finite_input_is_refused(model):
    with pytest.raises(ek.ConfigError, match="NaN"):
        model.inverse([np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(ek.ConfigError, match="NaN"):
        model.forward([0, 0, np.inf, 0, 0, 0], check_limits=False)
    with pytest.raises(ek.ConfigError, match=r"shape \(\.\.\., 6\)"):
        model.inverse([1.0, 2.0])


def test_rail_force_is_the_slider_spring_force(platform, rng):
    """Eq. (6), d_s = c_s F_s: the chain pushes its slider along the rail with s / c_s (N)."""
    c_s = 150.25
    res = ek.LinearModel(platform, actuator_compliance=c_s).solve_inverse(random_poses(rng, 5, 3.0, 1.0))
    np.testing.assert_allclose(res.extras["rail_force"], res.actuators / c_s, rtol=1e-9, atol=1e-12)
    free = ek.LinearModel(platform, actuator_compliance=math.inf).solve_inverse(random_poses(rng, 5, 3.0, 1.0))
    np.testing.assert_allclose(free.extras["rail_force"], 0.0, atol=1e-9)  # N: sliders free


def test_flexure_stress_invariants(free, rng):
    # a translation along the x-rails moves legs 1, 3, 4, 6 rigidly: no stress in their flexures
    stress = free.solve_inverse([5.0, 0, 0, 0, 0, 0]).extras["flexure_stress"]
    assert stress.shape == (6, 2)
    np.testing.assert_allclose(stress[[0, 2, 3, 5]], 0.0, atol=1e-8)  # MPa
    assert np.all(stress[[1, 4]] > 100.0)
    # von Mises is homogeneous of degree one in a linear model, and mirror-symmetric
    q = random_poses(rng, 1, 3.0, 1.0)[0]
    s1 = free.solve_inverse(q).extras["flexure_stress"]
    np.testing.assert_allclose(free.solve_inverse(-2.5 * q).extras["flexure_stress"], 2.5 * s1, rtol=1e-9)
    mirrored = free.solve_inverse(mirror_pose(q)).extras["flexure_stress"]
    np.testing.assert_allclose(mirrored, s1[[5, 4, 3, 2, 1, 0]], rtol=1e-9)
