"""ek.fea.FEAModel: the FEA solvers behind the model interface, checked against independent references.

* Linear OpenSees through the adapter vs the paper's linear model (free sliders, c_s = ∞) —
  the inverse, the forward against linear theory of the free platform, and ``ek.plan``.
* CalculiX NLGEOM through ``ek.check`` vs the NonlinearModel (free sliders).
"""

import math

import numpy as np
import pytest

import elastokin as ek
from elastokin.models import Status

from . import references

fea = pytest.importorskip("elastokin.fea")

pytestmark = pytest.mark.fea

#: The linear FEA and the linear model agree to 0.002 µm (README, Models table): beams of the
#: same Euler–Bernoulli sections, the mesh exact for end-loaded linear beams.
LINEAR_S = 2e-6  # mm
#: Forward pose, mm and degrees: the same agreement, carried through the 6×6 platform stiffness.
LINEAR_POSE = 1e-5
#: Rail forces are ≈ 3 N here; 1e-4 N is 3e-5 of them, well above the solver's 1e-12 tolerances.
LINEAR_FORCE = 1e-4  # N
#: CalculiX bricks vs the rod model, free-sliders IK (tests/test_nonlinear_vs_fea.py, issue 4).
CALCULIX_S = 1e-3  # mm
#: Peak flexure stress, CalculiX vs the rod model: bricks ≈ 0.5 % softer, section forces read at
#: element ends; 2 % as between the solvers in tests/test_fea_solvers.py (measured 395.0 vs 393.9 MPa).
CALCULIX_STRESS = 0.02


_need = references.need_solver


def _linear_free_platform(model: ek.LinearModel, s):
    """Linear theory, sliders held at ``s``, platform free and unloaded: pose (mm, deg), rail forces (N).

    Platform equilibrium ``Σ_i Ad_iᵀ K_i (Ad_i d − u_i s_i) = 0`` for ``d`` (mm, rad).
    """
    Ad, K = model.joint_adjoints, model.chain_stiffness
    u = np.zeros((6, 6))
    u[:, :3] = model.platform.directions
    K_P = np.einsum("iba,ibc,icd->ad", Ad, K, Ad)
    d = np.linalg.solve(K_P, np.einsum("iba,ibc,ic->a", Ad, K, u * s[:, None]))
    pose = np.r_[d[:3], np.degrees(d[3:])]
    F = model.chain_wrenches(pose[None], s[None])[0]
    return pose, np.einsum("ia,ia->i", F[:, :3], model.platform.directions)


def test_linear_opensees_adapter_matches_the_linear_model(platform):
    _need("opensees")
    model = fea.FEAModel(platform, solver="opensees", nlgeom=False)
    linear = ek.LinearModel(platform, actuator_compliance=math.inf)
    poses = np.array([[1.0, 0, 0, 0, 0, 0], [0, 0.5, 0.3, 0.5, 0, 0]])
    ik = model.solve_inverse(poses)
    assert isinstance(ik, ek.IKResult) and list(ik.status) == [Status.OK, Status.OK]
    assert np.abs(ik.actuators - linear.inverse(poses)).max() <= LINEAR_S
    # the same vocabulary as the models: free sliders carry no rail force
    assert ik.extras["flexure_stress"].shape == (2, 6, 2)
    assert np.abs(ik.extras["rail_force"]).max() <= LINEAR_FORCE

    s = np.array([1.0, 0.2, -0.3, 0.5, 0.0, 0.1])
    fk = model.solve_forward(s[None])
    pose, rail = _linear_free_platform(linear, s)
    assert np.abs(fk.poses[0] - pose).max() <= LINEAR_POSE
    # rail_force means what it means in the models: the chain's force on its slider
    assert np.abs(fk.extras["rail_force"][0] - rail).max() <= LINEAR_FORCE
    np.testing.assert_array_equal(model.forward(s), fk.poses[0])  # shape of the input


def test_plan_through_the_fea(platform):
    """A trajectory planned with the FEA as the model: every sample checked and solved by OpenSees."""
    _need("opensees")
    model = fea.FEAModel(platform, solver="opensees", nlgeom=False)
    traj = ek.plan(ek.line([0] * 6, [1, 0, 0, 0, 0, 0]), platform, model=model, rate=50.0)
    assert traj.model == "opensees-linear" and len(traj.times) > 10 and "stress" in traj.check.checked
    linear = ek.LinearModel(platform, actuator_compliance=math.inf)
    assert np.abs(traj.actuators - linear.inverse(traj.platform_poses)).max() <= LINEAR_S


def test_check_through_calculix(platform):
    """``ek.check`` with the FEA as the model: CalculiX NLGEOM inverse and its flexure stresses."""
    _need("calculix")
    pose = np.array([[6.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    model = fea.FEAModel(platform, solver="calculix")
    res = ek.check(platform, pose, model=model)
    assert res.model == "calculix-nlgeom" and res.passed and "stress" in res.checked
    ref = ek.NonlinearModel(platform, ik_mode="free-sliders").solve_inverse(pose)
    assert np.abs(res.actuators - ref.actuators).max() <= CALCULIX_S
    # the stroke margin is the check's own arithmetic on the FEA's inputs (stroke ±12 mm)
    assert res.margins["stroke"][0] == pytest.approx(12.0 - np.abs(res.actuators).max(), abs=1e-12)
    assert res.stress.max() == pytest.approx(ref.extras["flexure_stress"].max(), rel=CALCULIX_STRESS)


def test_a_failed_solver_run_is_a_status_not_a_number(platform, tmp_path):
    """A ccx that reports an *ERROR: every pose it failed on (each retried alone) is ``not-converged``
    with the solver's message; ``inverse`` raises ConvergenceError (exit code 1)."""
    _need("calculix")
    broken = tmp_path / "ccx"
    broken.write_text("#!/bin/sh\necho ' *ERROR in this run: made to fail'\nexit 1\n")
    broken.chmod(0o755)
    model = fea.FEAModel(platform, solver="calculix", executable=str(broken))
    res = model.solve_inverse(np.zeros((2, 6)))
    assert list(res.status) == [Status.NOT_CONVERGED] * 2 and np.isnan(res.actuators).all()
    assert "made to fail" in res.reason[0]
    with pytest.raises(ek.ConvergenceError, match="made to fail"):
        model.inverse(np.zeros(6))


def test_missing_solver_raises_at_construction(platform):
    with pytest.raises(ek.SolverError, match="not found"):
        fea.FEAModel(platform, solver="calculix", executable="no-such-ccx-binary")
    with pytest.raises(ek.ConfigError, match="solver must be one of"):
        fea.FEAModel(platform, solver="abaqus")
