"""NonlinearModel: exact Kirchhoff-rod chains, rigid platform — fast invariants.

The FEA comparisons are in test_nonlinear_vs_fea.py (marker ``fea``).
"""

import dataclasses
import math

import numpy as np
import pytest

import elastokin as ek
from elastokin.models.linear import chain_stiffness, joint_adjoints
from elastokin.models.nonlinear import DEFAULT_STEPS
from elastokin.paper import TABLE2_POSES
from elastokin.transforms import rotation_matrix

from .conftest import mirror_actuators, mirror_pose, random_poses

TO_RAD = np.r_[np.ones(3), np.full(3, np.pi / 180.0)]


@pytest.fixture(scope="module")
def eq(platform):
    return ek.NonlinearModel(platform)


@pytest.fixture(scope="module")
def free(platform):
    return ek.NonlinearModel(platform, ik_mode="free-sliders")


@pytest.fixture(scope="module")
def poses():
    rng = np.random.default_rng(4)
    return np.r_[TABLE2_POSES, -TABLE2_POSES, random_poses(rng, 6)]


# -- interface ----------------------------------------------------------------------------------
def test_registered():
    assert ek.MODELS["nonlinear"] is ek.NonlinearModel
    assert ek.NonlinearModel.name == "nonlinear"


def test_bad_arguments_are_refused(platform):
    with pytest.raises(ek.ConfigError, match="ik_mode"):
        ek.NonlinearModel(platform, ik_mode="Equilibrium")
    with pytest.raises(ek.ConfigError, match="steps"):
        ek.NonlinearModel(platform, steps=(0, 1, 1))
    with pytest.raises(ek.ConfigError, match="integrator"):
        ek.NonlinearModel(platform, integrator="euler")
    with pytest.raises(ek.ConfigError, match="tangent_steps"):
        ek.NonlinearModel(platform, tangent_steps=(1, 0, 1))


def test_home_is_zero(eq, free):
    for m in (eq, free):
        res = m.solve_inverse(np.zeros(6))
        np.testing.assert_allclose(res.actuators, 0.0, atol=1e-12)
        np.testing.assert_allclose(res.extras["flexure_stress"], 0.0, atol=1e-9)
    np.testing.assert_allclose(eq.forward(np.zeros(6)), 0.0, atol=1e-12)


def test_batch_shapes_and_extras(eq, poses):
    flat = eq.solve_inverse(poses[:4])
    assert flat.extras["flexure_stress"].shape == (4, 6, 2)
    assert flat.extras["rail_force"].shape == (4, 6)
    one = eq.inverse(poses[1])
    assert one.shape == (6,)
    np.testing.assert_allclose(one, flat.actuators[1], atol=1e-9)
    cube = eq.solve_inverse(poses[:4].reshape(2, 2, 6))
    assert cube.actuators.shape == (2, 2, 6) and cube.extras["flexure_stress"].shape == (2, 2, 6, 2)
    np.testing.assert_allclose(cube.actuators.reshape(4, 6), flat.actuators, atol=1e-9)


def test_warm_start_gives_the_cold_answer(platform, poses):
    cold = ek.NonlinearModel(platform, warm_start=False).inverse(poses, check_limits=False)
    warm = ek.NonlinearModel(platform).inverse(poses, check_limits=False)
    np.testing.assert_allclose(warm, cold, atol=1e-9)  # mm: both converge to 1e-10


# -- fast paths agree with the plain path ---------------------------------------------------------
# The fast paths (fast inverse()/forward() without stresses, the first-order predictor, chord
# steps, warm starts along a batch or a Tracker) change how Newton gets there, not the
# equations: they must land on the plain cold solve to well within the 1e-10 tolerance.
FAST_TOL = 1e-9  # mm (s, or pose translation; rotations compared in degrees × 1e-9 too)


def _through(rng, n_random=6, steps=15):
    """Seeded random poses within ±6 mm/±3°, and a trajectory visiting them in small steps."""
    targets = random_poses(rng, n_random)
    legs, at = [], []
    start = np.zeros(6)
    for q in targets:
        legs.append(start + np.linspace(0.0, 1.0, steps + 1)[1:, None] * (q - start))
        at.append(len(legs) * steps - 1)
        start = q
    return targets, np.concatenate(legs), np.array(at)


@pytest.mark.parametrize("mode", ["equilibrium", "free-sliders", "forward"])
def test_fast_paths_agree_with_the_cold_plain_solve(platform, mode):
    rng = np.random.default_rng(11)
    targets, path, at = _through(rng)
    ik_mode = "equilibrium" if mode == "forward" else mode
    model = ek.NonlinearModel(platform, ik_mode=ik_mode)
    cold = ek.NonlinearModel(platform, ik_mode=ik_mode, warm_start=False, tangent_steps=DEFAULT_STEPS)  # exact Newton
    if mode == "forward":  # the same trajectory, as slider inputs
        path = model.inverse(path, check_limits=False)
        targets = path[at]
        solve, fast = cold.solve_forward, model.forward
        tracker_call = model.tracker().forward
    else:
        solve, fast = cold.solve_inverse, model.inverse
        tracker_call = model.tracker().inverse
    # reference: each pose alone, from home, the plain path (with stresses, continuation)
    ref = np.array(
        [getattr(solve(q, check_limits=False), "poses" if mode == "forward" else "actuators") for q in targets]
    )
    batch = fast(path, check_limits=False)  # a trajectory batch: warm + predictor + chord
    one_by_one = np.array([tracker_call(q, check_limits=False) for q in path])  # servo loop
    shuffled = fast(targets[::-1], check_limits=False)[::-1]  # independent poses, warm from the nearer
    for got in (batch[at], one_by_one[at], shuffled):
        np.testing.assert_allclose(got, ref, atol=FAST_TOL)
    np.testing.assert_allclose(one_by_one, batch, atol=FAST_TOL)


@pytest.mark.parametrize("mode", ["equilibrium", "forward"])
def test_scattered_batch_is_solved_in_a_local_order_with_the_same_answer(platform, mode):
    """A batch of scattered poses is solved along a Morton curve (warm starts from near poses):
    the answers are those of each pose alone from home with exact Newton (to 1e-9 mm), and
    do not depend on the order the batch is given in."""
    rng = np.random.default_rng(21)
    model = ek.NonlinearModel(platform)
    exact = ek.NonlinearModel(platform, warm_start=False, tangent_steps=DEFAULT_STEPS)
    x = random_poses(rng, 40)
    fn, ref_fn = model.inverse, exact.inverse
    if mode == "forward":
        x = model.inverse(x, check_limits=False)
        fn, ref_fn = model.forward, exact.forward
    ref = np.array([ref_fn(a, check_limits=False) for a in x])
    np.testing.assert_allclose(fn(x, check_limits=False), ref, atol=FAST_TOL)
    perm = rng.permutation(len(x))
    np.testing.assert_allclose(fn(x[perm], check_limits=False), ref[perm], atol=FAST_TOL)


def test_locality_order():
    from elastokin.models.nonlinear import locality_order

    rng = np.random.default_rng(3)
    scattered = random_poses(rng, 500)
    order = locality_order(scattered)
    assert order is not None and np.array_equal(np.sort(order), np.arange(500))
    step = lambda q: np.abs(np.diff(q, axis=0)).max(axis=1).sum()  # noqa: E731
    assert step(scattered[order]) < 0.5 * step(scattered)
    path = np.linspace(0.0, 1.0, 200)[:, None] * scattered[0]  # a trajectory keeps its order
    assert locality_order(path) is None
    assert locality_order(scattered[:2]) is None


def test_fast_inverse_equals_solve_inverse(eq, poses):
    np.testing.assert_allclose(
        eq.inverse(poses, check_limits=False), eq.solve_inverse(poses, check_limits=False).actuators, atol=FAST_TOL
    )


def test_trajectory_needs_few_iterations(platform):
    """The predictor and chord steps are in use: a dense trajectory costs ≤ 5 iterations a pose
    (cold: ≈ 6 from home), of which the first is the predictor and costs no integration."""
    _, path, _ = _through(np.random.default_rng(12), n_random=3, steps=400)
    res = ek.NonlinearModel(platform).solve_inverse(path, check_limits=False)
    assert res.ok.all()
    assert np.median(res.iterations[1:]) <= 4 and res.iterations[1:].max() <= 8


def test_tracker_recovers_after_a_failure(eq):
    tr = eq.tracker()
    s1 = tr.inverse([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ek.UnreachablePoseError):
        tr.inverse([0.0, 0.0, 40.0, 0, 0, 0])
    np.testing.assert_allclose(tr.inverse([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), s1, atol=FAST_TOL)
    chunk = tr.inverse(np.array([[1.0, 0, 0, 0, 0, 0], [1.001, 0, 0, 0, 0, 0]]))
    assert chunk.shape == (2, 6)
    tr.reset()
    np.testing.assert_allclose(tr.inverse([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), s1, atol=FAST_TOL)


def test_single_pose_starts_from_home(platform):
    """model.inverse keeps no state between calls: the same pose gives the same bits."""
    m = ek.NonlinearModel(platform)
    q = np.array([2.0, -1.0, 3.0, 1.0, 0.5, -1.0])
    a = m.inverse(q)
    m.inverse([5.0, 5.0, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(m.inverse(q), a)


# -- invariants ---------------------------------------------------------------------------------
def test_ik_fk_identity(eq, poses):
    res = eq.solve_inverse(poses, check_limits=False)
    assert res.ok.all() and res.residual.max() <= 1e-10
    back = eq.solve_forward(res.actuators, check_limits=False)
    assert back.ok.all()
    np.testing.assert_allclose(back.poses[:, :3], poses[:, :3], atol=1e-9)  # mm
    np.testing.assert_allclose(
        back.poses[:, 3:] * np.pi / 180 * 25.0, poses[:, 3:] * np.pi / 180 * 25.0, atol=1e-9
    )  # rotations as mm at the 25 mm joint radius
    np.testing.assert_allclose(np.abs(back.extras["platform_wrench"]).max(), 0.0, atol=1e-6)  # N, N·mm


def test_free_sliders_have_zero_rail_force(free, poses):
    res = free.solve_inverse(poses, check_limits=False)
    assert res.ok.all()
    assert np.abs(res.extras["rail_force"]).max() <= 1e-8  # N
    # the held platform carries a residual wrench: the two IK definitions differ
    assert np.abs(res.extras["platform_wrench"]).max() > 1.0


def test_mirror_symmetry(eq, free, poses):
    for m in (eq, free):
        s = m.inverse(poses, check_limits=False)
        s_m = m.inverse(mirror_pose(poses), check_limits=False)
        np.testing.assert_allclose(s_m, mirror_actuators(s), atol=1e-9)


def _linear_equilibrium_matrix(platform):
    """Linearised equilibrium IK at home: s = M d, from the paper's chain stiffnesses (eq. 19)."""
    K, Ad = chain_stiffness(platform), joint_adjoints(platform)
    K_P = np.einsum("iba,ibc,icd->ad", Ad, K, Ad)
    u = np.zeros((6, 6))
    u[:, :3] = platform.directions
    cols = np.einsum("iba,ibc,ic->ai", Ad, K, u)  # ∂(platform wrench)/∂s_i
    return np.linalg.solve(cols, K_P)


@pytest.mark.parametrize("mode", ["free-sliders", "equilibrium"])
def test_second_order_agreement_with_linear(platform, mode):
    """|s_nonlinear − s_linear| = O(|pose|²): the rod model linearises to eq. (19)."""
    model = ek.NonlinearModel(platform, ik_mode=mode)
    if mode == "free-sliders":
        M = ek.LinearModel(platform, actuator_compliance=math.inf).jacobian
    else:
        M = _linear_equilibrium_matrix(platform)
    direction = np.array([6.0, -4.0, 5.0, 2.0, -3.0, 1.5])
    scales = 0.5 ** np.arange(1, 6)
    ratios = []
    for eps in scales:
        pose = eps * direction
        d = model.inverse(pose) - M @ (pose * TO_RAD)
        ratios.append(np.abs(d).max() / eps**2)
    ratios = np.array(ratios)
    # bounded and converging to the second-order coefficient (≈ 1.9 mm per unit scale²)
    assert ratios.max() < 5.0
    assert abs(ratios[-1] / ratios[-2] - 1) < 0.02


def _rigid_like(platform, f, rod_factor=10.0):
    """Flexures f × shorter and f × thinner (EI/l ∝ f³ → 0), rods longer and stiffer, same joints."""
    legs = []
    for leg in platform.legs:
        lf, uf, rod = leg.lower_flexure, leg.upper_flexure, leg.rod
        lf2 = dataclasses.replace(lf, length=lf.length * f, diameter=lf.diameter * f)
        uf2 = dataclasses.replace(uf, length=uf.length * f, diameter=uf.diameter * f)
        mat = dataclasses.replace(rod.material, youngs_modulus=rod.material.youngs_modulus * rod_factor)
        rod2 = dataclasses.replace(rod, length=leg.length - lf2.length - uf2.length, material=mat)
        legs.append(dataclasses.replace(leg, lower_flexure=lf2, rod=rod2, upper_flexure=uf2))
    return platform.replace(legs=tuple(legs))


def test_rigid_limit(platform):
    """Soft, short flexures and stiff rods → constant-length legs on point joints (RigidModel)."""
    pose = np.array([4.0, -3.0, 3.0, 1.5, -1.0, 2.0])
    errors = []
    for f in (0.2, 0.1, 0.05):
        p = _rigid_like(platform, f)
        s_nl = ek.NonlinearModel(p, ik_mode="free-sliders").inverse(pose)
        s_rigid = ek.RigidModel(p).inverse(pose)
        errors.append(np.abs(s_nl - s_rigid).max())
    errors = np.array(errors)
    full = np.abs(
        ek.NonlinearModel(platform, ik_mode="free-sliders").inverse(pose) - ek.RigidModel(platform).inverse(pose)
    ).max()
    assert errors[-1] < 0.1 * full  # 3.3 µm vs 63 µm on the real platform
    rate = np.polyfit(np.log([0.2, 0.1, 0.05]), np.log(errors), 1)[0]
    assert 0.9 < rate < 1.1  # first order in the flexure length: the effective pivot is inside the flexure


def chain_tangent_error(eq, pose, leg=1, h=1e-5):
    """Largest difference, per column's largest entry, between the chain's analytic tangent
    ``∂(wrench)/∂(upper-joint δP, δφ, s)`` at the pose's inputs and central differences (step h)."""
    from scipy.spatial.transform import Rotation

    pose = np.asarray(pose, dtype=float)
    s = eq.inverse(pose)
    R = rotation_matrix(pose[3:])
    platform = eq.platform
    P = platform.home_position + pose[:3] + R @ platform.platform_joints[leg]
    sol = eq.solve_chain(leg, s[leg], P, R)
    fd = np.zeros((6, 7))
    for k in range(7):
        w = []
        for sign in (1, -1):
            dP, R2, s2 = P.copy(), R, s[leg]
            if k < 3:
                dP[k] += sign * h
            elif k < 6:
                R2 = Rotation.from_rotvec(sign * h * np.eye(3)[k - 3]).as_matrix() @ R
            else:
                s2 = s[leg] + sign * h
            w.append(eq.solve_chain(leg, s2, dP, R2, initial=sol.base_wrench).wrench)
        fd[:, k] = (w[0] - w[1]) / (2 * h)
    analytic = np.c_[sol.tangent, sol.d_wrench_ds]
    scale = np.abs(analytic).max(axis=0)
    return float(np.abs((analytic - fd) / scale).max())


def test_chain_tangent_matches_finite_differences(eq):
    """∂(chain wrench)/∂(upper-joint pose, s) analytic vs central differences."""
    assert chain_tangent_error(eq, [3.0, -2.0, 4.0, 1.0, 2.0, -1.5]) <= 1e-6


def test_newton_converges_quadratically_from_home(platform, eq):
    """Few iterations from home: the analytic platform Jacobian is exact (``tangent_steps=steps``:
    Newton proper), and the default coarse tangent costs at most one iteration more."""
    exact = ek.NonlinearModel(platform, tangent_steps=DEFAULT_STEPS, warm_start=False)
    res = exact.solve_inverse(TABLE2_POSES)
    assert res.ok.all() and (res.extras["substeps"] == 1).all()
    assert res.iterations.max() <= 7
    fast = ek.NonlinearModel(platform, warm_start=False).solve_inverse(TABLE2_POSES)
    assert fast.ok.all() and (fast.iterations <= res.iterations + 1).all()


# -- discretisation -----------------------------------------------------------------------------
@pytest.mark.parametrize("integrator, order", [("rk6", 6), ("rk4", 4)])
def test_discretisation_converges_at_the_design_order(platform, integrator, order):
    pose = np.array([[0.0, 0.0, 6.0, 0.0, 0.0, 0.0], [4.0, -4.0, 3.0, 2.0, -2.0, 3.0]])
    ref = ek.NonlinearModel(platform, steps=(32, 4, 32)).inverse(pose)
    ks = np.array([2, 3, 4, 6])
    err = [
        np.abs(ek.NonlinearModel(platform, steps=(k, 1, k), integrator=integrator).inverse(pose) - ref).max()
        for k in ks
    ]
    slope = -np.polyfit(np.log(ks), np.log(err), 1)[0]
    assert order - 0.6 < slope < order + 1.0
    if integrator == "rk6":
        assert err[-1] < 1e-8  # mm: the default (6, 1, 6) stays below 10 nm (3.8 nm here)


# -- loads --------------------------------------------------------------------------------------
def test_zero_load_is_unloaded(platform, eq, poses):
    loaded = ek.NonlinearModel(platform, payload_mass=0.0, payload_com=(5.0, 1.0, 20.0), wrench=np.zeros(6))
    np.testing.assert_array_equal(
        loaded.inverse(poses[:3], check_limits=False), eq.inverse(poses[:3], check_limits=False)
    )


def test_payload_on_a_pure_z_pose(platform, eq):
    mass = 1.0  # kg: 9.81 N
    pose = np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0])
    loaded = ek.NonlinearModel(platform, payload_mass=mass)
    s0 = eq.inverse(pose)
    s1 = loaded.inverse(pose)
    np.testing.assert_allclose(s1, mirror_actuators(s1), atol=1e-9)  # load and pose mirror-symmetric
    assert np.abs(s1 - s0).max() > 1e-3  # mm: the sliders compensate the sag
    # driving the unloaded inputs with the payload on: the platform sinks by ≈ W / K_zz
    q = loaded.forward(s0)
    K = ek.LinearModel(platform).stiffness().platform
    sag_linear = np.linalg.solve(K, np.r_[0, 0, -mass * 9.81, 0, 0, 0])[2]
    assert q[2] - pose[2] < 0
    assert abs((q[2] - pose[2]) / sag_linear - 1) < 0.2  # the stiffness at z = 3 mm is not home's
    np.testing.assert_allclose(q[[1, 3, 5]], 0.0, atol=1e-9)  # no y, rx, rz by symmetry
    # inverse with the payload is the inverse of forward with the payload
    np.testing.assert_allclose(loaded.forward(s1), pose, atol=1e-9)


def test_payload_equals_its_wrench(platform):
    mass, com = 0.1, np.array([3.0, -2.0, 15.0])
    pose = np.array([2.0, 1.0, -2.0, 0.0, 0.0, 0.0])  # no rotation: R c = c
    weight = np.array([0.0, 0.0, -mass * 9.81])
    a = ek.NonlinearModel(platform, payload_mass=mass, payload_com=com).inverse(pose)
    b = ek.NonlinearModel(platform, wrench=np.r_[weight, np.cross(com, weight)]).inverse(pose)
    np.testing.assert_allclose(a, b, atol=1e-9)


def test_gravity_direction_is_configurable(platform):
    pose = np.zeros(6)
    sx = ek.NonlinearModel(platform, payload_mass=0.1, gravity=(9.81, 0, 0)).inverse(pose)
    sw = ek.NonlinearModel(platform, wrench=(0.981, 0, 0, 0, 0, 0)).inverse(pose)
    np.testing.assert_allclose(sx, sw, atol=1e-9)


def test_free_sliders_ignore_platform_loads(platform, free):
    loaded = ek.NonlinearModel(platform, ik_mode="free-sliders", payload_mass=1.0)
    np.testing.assert_allclose(loaded.inverse(TABLE2_POSES[0]), free.inverse(TABLE2_POSES[0]), atol=1e-12)


# -- stresses -----------------------------------------------------------------------------------
def test_stress_at_small_poses_matches_linear(platform, free):
    """Same (pose, s): flexure stresses agree with the linear chain wrenches to first order."""
    linear = ek.LinearModel(platform)
    rel = []
    for eps in (0.1, 0.01):  # axial forces from second-order slider differences fade as |pose|
        pose = eps * np.array([0.5, -0.3, 0.4, 0.2, 0.1, -0.3])
        nl = free.solve_inverse(pose)
        stress_lin = linear._loads(pose[None], nl.actuators[None])["flexure_stress"][0]
        rel.append(np.abs(nl.extras["flexure_stress"] / stress_lin - 1).max())
    assert rel[1] < 0.01 and rel[1] < rel[0] / 3  # relative difference O(|pose|)


def test_stress_formula_at_the_lower_clamp(eq):
    pose = np.array([6.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    res = eq.solve_inverse(pose)
    platform = eq.platform
    R = rotation_matrix(pose[3:])
    leg = 1
    P = platform.home_position + pose[:3] + R @ platform.platform_joints[leg]
    sol = eq.solve_chain(leg, res.actuators[leg], P, R)
    n, m0 = sol.base_wrench[:3], sol.base_wrench[3:]
    axis = platform.leg_axes[leg]
    sec = platform.legs[leg].lower_flexure.section
    N, T = n @ axis, m0 @ axis
    Mb = np.linalg.norm(m0 - T * axis)
    sigma = abs(N) / sec.area + Mb / sec.section_modulus
    tau = abs(T) * sec.radius / sec.polar_moment
    vm_clamp = math.sqrt(sigma**2 + 3 * tau**2)
    vm_max = res.extras["flexure_stress"][leg, 0]
    assert vm_clamp <= vm_max + 1e-9
    assert vm_max < 1.2 * vm_clamp  # the moment peaks near the clamp
    np.testing.assert_allclose(sol.rail_force, res.extras["rail_force"][leg], atol=1e-8)


# -- failures are explicit ----------------------------------------------------------------------
def test_unreachable_pose(eq):
    res = eq.solve_inverse([0.0, 0.0, 40.0, 0, 0, 0])
    assert res.status[()] == "unreachable" and np.isnan(res.actuators).all() and res.reason[()]
    with pytest.raises(ek.UnreachablePoseError):
        eq.inverse([0.0, 0.0, 40.0, 0, 0, 0])


def test_not_converged_is_reported(platform):
    m = ek.NonlinearModel(platform, max_iterations=2, max_substeps=1)
    res = m.solve_inverse(TABLE2_POSES[2])
    assert res.status[()] == "not-converged" and not res.converged[()]
    assert "Newton did not reach" in res.reason[()]
    assert np.isnan(res.actuators).all()
    with pytest.raises(ek.ConvergenceError, match="continuation"):
        m.inverse(TABLE2_POSES[2])


def test_continuation_rescues_a_weak_newton(platform, eq):
    """With few iterations allowed, pose stepping from home still reaches the same answer."""
    pose = np.array([6.0, -6.0, 6.0, 3.0, -3.0, 3.0])
    m = ek.NonlinearModel(platform, max_iterations=6, warm_start=False)
    res = m.solve_inverse(pose, check_limits=False)
    assert res.ok and res.extras["substeps"][()] > 1
    np.testing.assert_allclose(res.actuators, eq.inverse(pose, check_limits=False), atol=1e-9)


def test_centerlines_land_on_the_upper_joints(platform):
    """An independent integrator (SciPy DOP853) from the solved base wrenches closes each chain."""
    from elastokin.transforms import rotation_matrix

    model = ek.NonlinearModel(platform)
    pose = np.array([6.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    s = model.inverse(pose)
    lines = model.centerlines(pose, s)
    assert lines.shape == (6, 63, 3)
    joints = platform.home_position + pose[:3] + platform.platform_joints @ rotation_matrix(pose[3:]).T
    np.testing.assert_allclose(lines[:, -1], joints, atol=1e-6)  # mm: two integrators, one answer
    np.testing.assert_allclose(lines[:, 0], platform.base_joints + s[:, None] * platform.directions, atol=1e-12)
    # legs 2 and 5 bend at x = 6 mm (their sliders barely move); 1, 3, 4, 6 nearly translate
    # rigidly (equilibrium IK leaves them ≈ 0.07 µm of bending to hold the platform still)
    chord = lines[:, -1] - lines[:, 0]
    unit = chord / np.linalg.norm(chord, axis=1, keepdims=True)
    sag = np.linalg.norm(np.cross(lines - lines[:, :1], unit[:, None, :]), axis=2).max(axis=1)  # mm
    assert sag[[1, 4]].min() > 0.1 and sag[[0, 2, 3, 5]].max() < 1e-3


# -- batches on every core, the kernel cache ----------------------------------------------------
@pytest.mark.parametrize("mode", ["equilibrium", "free-sliders", "forward"])
def test_threads_give_the_single_thread_bits(platform, monkeypatch, mode):
    """A batch larger than a chunk runs its chunks on threads: the same bits on 1 and 2 threads,
    and each pose the exact-Newton answer from home (to 1e-9 mm, as the other fast paths)."""
    import numba

    from elastokin.models.nonlinear import CHUNK

    rng = np.random.default_rng(31)
    model = ek.NonlinearModel(platform, ik_mode="equilibrium" if mode == "forward" else mode)
    x = random_poses(rng, 2 * CHUNK + 17)
    fn = model.solve_inverse
    if mode == "forward":
        x = model.inverse(x, check_limits=False)
        fn = model.solve_forward
    runs = []
    for threads in (1, 2):
        monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", threads)
        res = fn(x, check_limits=False)
        runs.append(res.poses if mode == "forward" else res.actuators)
        assert res.ok.all()
    np.testing.assert_array_equal(runs[0], runs[1])
    exact = ek.NonlinearModel(platform, ik_mode=model.ik_mode, warm_start=False, tangent_steps=DEFAULT_STEPS)
    pick = rng.choice(len(x), 8, replace=False)
    ref = (
        exact.solve_forward(x[pick], check_limits=False).poses
        if mode == "forward"
        else exact.solve_inverse(x[pick], check_limits=False).actuators
    )
    np.testing.assert_allclose(runs[0][pick], ref, atol=FAST_TOL)


def test_stale_kernel_cache_is_cleared(tmp_path):
    """The kernel cache is keyed on the source of models/: a stale key clears the cache files."""
    from types import SimpleNamespace

    from elastokin.models import _cache

    folder = tmp_path / "cache"
    folder.mkdir()
    fake = SimpleNamespace(_cache=SimpleNamespace(_cache_path=str(folder)))
    (folder / "nonlinear.newton-1.py311.nbi").write_text("stale")
    (folder / "nonlinear.newton-1.py311.1.nbc").write_text("stale")
    (folder / _cache.KEY_FILE).write_text("0000\n")
    assert _cache.clear_stale([fake]) == 2
    assert not list(folder.glob("*.nb?"))
    assert (folder / _cache.KEY_FILE).read_text().strip() == _cache.source_key()
    (folder / "nonlinear.newton-1.py311.nbi").write_text("fresh")
    assert _cache.clear_stale([fake]) == 0  # same source: kept
    assert (folder / "nonlinear.newton-1.py311.nbi").exists()
