"""Flexure stresses and rail forces of the models against the FEA at the same equilibrium.

The nonlinear model's equilibrium IK gives slider inputs for x = 6 mm, z = 6 mm and
(3°, 3°, 3°); the model's forward solution at those inputs (sliders held, platform free,
unloaded — or under a dead payload wrench) is compared with the large-deflection FEA forward
analysis of the same inputs: CalculiX NLGEOM (B32R beams expanded into bricks) and OpenSees
(corotational Euler–Bernoulli beams).  The linear model is compared with the linear FEA at the
FEA's own equilibrium (the same pose and sliders, like for like).

Measured numbers and the mesh-convergence study behind the tolerances: docs/fea.md,
"Stresses and rail forces".
"""

import math

import numpy as np
import pytest

import elastokin as ek
from elastokin import fea
from elastokin.fea.results import von_mises
from elastokin.transforms import rotation_matrix

from .xdist_shared import shared_value

pytestmark = pytest.mark.fea

POSES = np.array([[6.0, 0, 0, 0, 0, 0], [0, 0, 6.0, 0, 0, 0], [0, 0, 0, 3.0, 3.0, 3.0]])
#: The dead wrench of tests/test_nonlinear_vs_fea.py (N, N·mm, base frame, at P): about a
#: 0.5 kg payload 30 mm off P, with side loads.
PAYLOAD = np.array([5.0, -3.0, -20.0, 150.0, -100.0, 50.0])

#: Tolerances per solver: stress relative to each pose's peak, rail force in N.  Measured
#: (docs/fea.md): the model is 0.03 % / 0.0007 N from OpenSees and 0.33 % / 0.04 N from CalculiX;
#: refining the default FEA mesh 2× moves the stresses by 0.006 % (OpenSees) and 0.02 %
#: (CalculiX), the rail forces by 0.0005 / 0.001 N, and the models' own discretisation is below
#: 1e-6.  So the mesh is not what separates the codes: CalculiX's bricks differ from beam theory
#: systematically (≈ 0.3 %, as for the poses).  OpenSees 0.2 % / 0.005 N: 7× the measured
#: difference, 30× the mesh error; CalculiX 1 % / 0.1 N: 3× the brick-vs-beam difference.
STRESS_RTOL = {"opensees": 2e-3, "calculix": 1e-2}
RAIL_ATOL = {"opensees": 5e-3, "calculix": 0.1}
#: Pose agreement of the nonlinear model with CalculiX NLGEOM, mm (1 µm, issue 4's bound; the
#: bricks are ≈ 0.5 % softer in the flexure-elastic part of the nonlinearity).
CALCULIX_POSE = 1e-3


def fea_end_stresses(platform, res) -> np.ndarray:
    """von Mises at both ends of each flexure from the FEA section forces, (n, 6, 2, 2) MPa."""
    d = np.array([[leg.lower_flexure.section.diameter, leg.upper_flexure.section.diameter] for leg in platform.legs])
    return von_mises(res.flexure_forces, d[None, :, :, None])


def model_clamp_stresses(platform, model, pose, s) -> np.ndarray:
    """von Mises of the nonlinear model at the two clamps of each leg, (6, 2) MPa: the bottom of
    the lower flexure (at the slider, section normal the leg axis) and the top of the upper
    flexure (at P_i, normal the leg axis turned with the platform), from the chain's base wrench
    ``(n, m0)`` and ``m(r) = m0 + n × (r − r0)``."""
    R = rotation_matrix(np.asarray(pose)[3:])
    home = platform.home_position
    out = np.zeros((6, 2))
    for i, leg in enumerate(platform.legs):
        joint = home + pose[:3] + R @ platform.platform_joints[i]
        sol = model.solve_chain(i, s[i], joint, R)
        n, m0 = sol.base_wrench[:3], sol.base_wrench[3:]
        r0 = platform.base_joints[i] + s[i] * platform.directions[i]
        for k, (r, axis, seg) in enumerate(
            ((r0, platform.leg_axes[i], leg.lower_flexure), (joint, R @ platform.leg_axes[i], leg.upper_flexure))
        ):
            m = m0 + np.cross(n, r - r0)
            N, T = n @ axis, m @ axis
            Mb = np.linalg.norm(m - T * axis)
            out[i, k] = von_mises(np.array([N, 0.0, T, Mb]), seg.section.diameter)
    return out


def peak_flexures(stress_max, rtol) -> set:
    """The flexures ``(leg, 0 lower / 1 upper)`` within ``rtol`` of the largest stress (mirror-image
    legs carry equal peaks: legs 2 and 5 at x = 6 mm)."""
    return {tuple(int(v) for v in ij) for ij in np.argwhere(stress_max >= (1 - rtol) * stress_max.max())}


@pytest.fixture(scope="module")
def model(platform):
    return ek.NonlinearModel(platform)


@pytest.fixture(scope="module")
def inputs(model):
    return model.inverse(POSES, check_limits=False)


@pytest.fixture(scope="module")
def own(model, inputs):
    return model.solve_forward(inputs, check_limits=False)


@pytest.fixture(scope="module")
def opensees(platform, inputs, tmp_path_factory):
    # one solve for the session, also when xdist gives this module's tests to both workers
    return shared_value(
        tmp_path_factory, "stress-opensees", lambda: fea.forward(platform, inputs, solver="opensees", nlgeom=True)
    )


def _compare_stresses(platform, model, own, ref, rows):
    tol = STRESS_RTOL[ref.solver]
    ends = fea_end_stresses(platform, ref)
    for k, row in enumerate(rows):
        got, want = own.extras["flexure_stress"][k], ref.max_von_mises[row]
        peak = want.max()
        assert np.abs(got - want).max() <= tol * peak, (k, np.abs(got - want).max() / peak)
        # the peak: the same flexure(s), and the same end of each
        top = peak_flexures(want, tol)
        assert top == peak_flexures(got, tol), k
        clamps = model_clamp_stresses(platform, model, own.poses[k], own.actuators[k])
        for leg, flex in top:
            fea_end = int(np.argmax(ends[row, leg, flex]))
            clamp_end = 0 if flex == 0 else 1  # lower flexure: at the slider; upper: at P_i
            at_clamp = math.isclose(clamps[leg, flex], got[leg, flex], rel_tol=1e-6)
            assert (clamp_end if at_clamp else 1 - clamp_end) == fea_end, (k, leg, flex)
        # and the stress at every clamp (an exactly located section)
        fea_clamps = np.stack([ends[row, :, 0, 0], ends[row, :, 1, 1]], axis=-1)
        assert np.abs(clamps - fea_clamps).max() <= tol * peak, k


def test_nonlinear_stresses_vs_opensees(platform, model, own, opensees):
    _compare_stresses(platform, model, own, opensees, range(len(POSES)))


def test_nonlinear_rail_forces_vs_opensees(own, opensees):
    got, want = own.extras["rail_force"], opensees.rail_force
    tol = RAIL_ATOL["opensees"]
    assert np.abs(got - want).max() <= tol
    big = np.abs(want) > 10 * tol
    assert big.sum() >= 6 and np.array_equal(np.sign(got[big]), np.sign(want[big]))  # the same sign


def test_loaded_rail_forces_and_the_payload_they_carry(platform):
    loaded = ek.NonlinearModel(platform, wrench=PAYLOAD)
    s = loaded.inverse(POSES[0], check_limits=False)
    res = loaded.solve_forward(s, check_limits=False)
    ref = fea.forward(platform, s, solver="opensees", nlgeom=True, wrench=PAYLOAD)
    np.testing.assert_allclose(res.extras["rail_force"], ref.rail_force, atol=RAIL_ATOL["opensees"])
    # the chains carry the payload's force down to the sliders: Σ slider_force = +F (the
    # reaction sign would give −F); 1e-6 N: the solver's equilibrium
    np.testing.assert_allclose(ref.slider_force.sum(axis=0), PAYLOAD[:3], atol=1e-6)
    unloaded = ek.NonlinearModel(platform).solve_forward(s, check_limits=False).extras["rail_force"]
    assert np.abs(unloaded - ref.rail_force).max() > 10 * RAIL_ATOL["calculix"]  # the payload matters here


def test_nonlinear_vs_calculix_nlgeom_x6(platform, model, own, inputs):
    """The default suite's nonlinear-vs-CalculiX NLGEOM case: pose, stresses and rail forces at
    x = 6 mm from one forward analysis."""
    ref = fea.forward(platform, inputs[:1], solver="calculix", nlgeom=True)
    np.testing.assert_allclose(ref.poses[0, :3], POSES[0, :3], atol=CALCULIX_POSE)
    _compare_stresses(platform, model, own, ref, [0])
    np.testing.assert_allclose(own.extras["rail_force"][0], ref.rail_force[0], atol=RAIL_ATOL["calculix"])


@pytest.mark.slow
def test_nonlinear_vs_calculix_nlgeom_all(platform, model, own, inputs):
    ref = fea.forward(platform, inputs, solver="calculix", nlgeom=True, workers=2, timeout=3600)
    np.testing.assert_allclose(ref.poses[:, :3], POSES[:, :3], atol=CALCULIX_POSE)
    _compare_stresses(platform, model, own, ref, range(len(POSES)))
    np.testing.assert_allclose(own.extras["rail_force"], ref.rail_force, atol=RAIL_ATOL["calculix"])


@pytest.mark.slow
def test_loaded_rail_forces_vs_calculix(platform):
    loaded = ek.NonlinearModel(platform, wrench=PAYLOAD)
    s = loaded.inverse(POSES[0], check_limits=False)
    ref = fea.forward(platform, s, solver="calculix", nlgeom=True, wrench=PAYLOAD, timeout=3600)
    res = loaded.solve_forward(s, check_limits=False)
    np.testing.assert_allclose(res.extras["rail_force"], ref.rail_force, atol=RAIL_ATOL["calculix"])
    np.testing.assert_allclose(ref.slider_force.sum(axis=0), PAYLOAD[:3], atol=1e-4)  # 7-digit .dat


def test_linear_model_vs_linear_fea(platform):
    """Like for like in linear theory: the linear model's chain loads at the linear FEA's own
    equilibrium (its pose and slider travel) against the FEA's stresses and rail forces."""
    linear = ek.LinearModel(platform, actuator_compliance=math.inf)
    s = linear.inverse(POSES)
    ref = fea.forward(platform, s, solver="opensees", nlgeom=False)
    loads = linear._loads(ref.poses, ref.actuators)
    peak = ref.max_von_mises.max(axis=(1, 2))
    assert (np.abs(loads["flexure_stress"] - ref.max_von_mises).max(axis=(1, 2)) <= 1e-3 * peak).all()
    np.testing.assert_allclose(loads["rail_force"], ref.rail_force, atol=1e-3 * np.abs(ref.rail_force).max())


#: Meshes of the stress convergence study: (flexure elements, grading, rod elements).
CONVERGENCE_MESHES = [(16, 16.0, 4), (32, 16.0, 4), (64, 16.0, 8)]


@pytest.mark.slow
@pytest.mark.parametrize("solver", ["calculix", "opensees"])
def test_stress_mesh_convergence(platform, inputs, solver):
    """Per-flexure max von Mises and rail forces at x = 6 mm on three meshes (each 2× the last):
    the default mesh (32 / 16 / 4) is within the tolerances' share of mesh error."""
    vm, rail = [], []
    for n, grading, rod in CONVERGENCE_MESHES:
        mesh = fea.MeshSpec(flexure_elements=n, flexure_grading=grading, rod_elements=rod)
        res = fea.forward(platform, inputs[:1], solver=solver, nlgeom=True, mesh=mesh, timeout=3600)
        vm.append(res.max_von_mises[0])
        rail.append(res.rail_force[0])
    peak = vm[-1].max()
    steps = [np.abs(vm[k + 1] - vm[k]).max() / peak for k in range(2)]
    print(
        f"\n{solver}: stress change 16→32 {100 * steps[0]:.3f} %, 32→64 {100 * steps[1]:.3f} % of "
        f"{peak:.1f} MPa; rail force change 32→64 {np.abs(rail[2] - rail[1]).max():.2e} N"
    )
    assert steps[1] <= STRESS_RTOL[solver] / 3  # the default mesh's share of the tolerance
    assert np.abs(rail[2] - rail[1]).max() <= RAIL_ATOL[solver] / 3
