"""The FEA backends against closed forms, the linear model, the paper and each other.

Measured (CalculiX 2.20, OpenSeesPy 3.7.1, default mesh; see docs/fea.md):

* linear FEA − LinearModel(c_s = ∞), Table II: ≤ 0.002 µm (CalculiX), ≤ 0.0006 µm (OpenSees);
* linear FEA − the paper's FEA column (ANSYS): ≤ 0.081 µm, i.e. within the paper's
  4–5 printed digits (the joint layout was fitted to Table II);
* large deflection, CalculiX − OpenSees, Table II: 0.14, 0.30, 0.70, 0.35, 0.32 µm.
"""

import math

import numpy as np
import pytest

import elastokin as ek
from elastokin.paper import TABLE2_FEA, TABLE2_POSES

from .xdist_shared import shared_value

PLATFORM = ek.load_platform("hou-6pss")
SOLVERS = ["calculix", "opensees"]
X6 = np.array([6.0, 0, 0, 0, 0, 0])

pytestmark = pytest.mark.fea


# each solved once for the session, also when xdist gives this module's tests to both workers
@pytest.fixture(scope="module")
def linear_ik(tmp_path_factory):
    return shared_value(
        tmp_path_factory,
        "fea-solvers-linear-ik",
        lambda: {s: ek.fea.inverse(PLATFORM, TABLE2_POSES, solver=s, nlgeom=False) for s in SOLVERS},
    )


def x6_inverse(tmp_path_factory, solver):
    """``ek.fea.inverse(hou-6pss, x = 6 mm, solver, nlgeom=True)`` on the default mesh, once per
    session (tests/test_shear_fea.py compares the shear-free OpenSees answer too)."""
    return shared_value(
        tmp_path_factory, f"x6-nlgeom-{solver}", lambda: ek.fea.inverse(PLATFORM, X6, solver=solver, nlgeom=True)
    )


@pytest.fixture(scope="module")
def x6_nlgeom(tmp_path_factory):
    return {s: x6_inverse(tmp_path_factory, s) for s in SOLVERS}


@pytest.mark.parametrize("solver", SOLVERS)
def test_cantilever_compliance_eq2(solver):
    flexure = PLATFORM.legs[0].lower_flexure
    C = flexure.compliance()[:3]
    fea = ek.fea.cantilever_compliance_fea(flexure, solver=solver)
    # measured: CalculiX −0.13 % (bending), −0.18 % (axial), −0.30 % (coupling); OpenSees exact.
    # 0.5 %: the issue's bound; the bricks' clamped ends make CalculiX slightly stiff.
    for i, j in [(0, 0), (1, 1), (2, 2), (0, 4), (1, 3)]:
        assert fea[i, j] == pytest.approx(C[i, j], rel=5e-3), (i, j)


@pytest.mark.parametrize("solver", SOLVERS)
def test_linear_fea_matches_linear_model(solver, linear_ik):
    # Linear FEA prescribes (rx, ry, rz) as a small rotation vector, as LinearModel does,
    # so the rotated Table II pose is compared like for like.
    res = linear_ik[solver]
    model = ek.LinearModel(PLATFORM, actuator_compliance=math.inf)
    diff_um = np.abs(res.actuators - model.inverse(TABLE2_POSES)) * 1e3
    assert diff_um.max() <= 0.05  # µm; the bound (measured ≤ 0.002 µm)
    paper_um = np.abs(res.actuators - TABLE2_FEA) * 1e3
    # The paper prints 4–5 digits (±0.05 µm at 4 decimals of mm); measured ≤ 0.081 µm.
    assert paper_um.max() <= 1.0
    assert res.model == f"{solver}-linear" and res.actuators.shape == (5, 6)
    assert res.wall_time_per_pose > 0 and res.solver_version


def test_linear_solvers_agree(linear_ik):
    diff = np.abs(linear_ik["calculix"].actuators - linear_ik["opensees"].actuators)
    assert diff.max() < 5e-6  # mm; measured 0.0013 µm: Euler–Bernoulli vs converged bricks


@pytest.mark.parametrize("solver", SOLVERS)
def test_large_deflection_x6(solver, x6_nlgeom, linear_ik):
    s_nl = x6_nlgeom[solver].actuators
    s_lin = linear_ik[solver].actuators[0]
    assert s_nl.shape == (6,)  # single pose in, single pose out
    # the issue quotes 0.582 → 0.288 mm (3 decimals: ±0.5 µm rounding, +0.2 µm solver spread)
    assert s_lin[1] == pytest.approx(0.582, abs=1e-3) and s_lin[4] == pytest.approx(-0.582, abs=1e-3)
    assert s_nl[1] == pytest.approx(0.288, abs=1e-3) and s_nl[4] == pytest.approx(-0.288, abs=1e-3)
    np.testing.assert_allclose(s_nl[[0, 2, 3, 5]], 6.0, atol=1e-6)  # x-rails follow x exactly


def test_large_deflection_solvers_agree_x6(x6_nlgeom):
    diff = np.abs(x6_nlgeom["calculix"].actuators - x6_nlgeom["opensees"].actuators)
    assert diff.max() < 1e-3  # mm = 1 µm, the bound (measured 0.14 µm)


@pytest.mark.parametrize("solver", SOLVERS)
def test_free_sliders_carry_no_rail_force(solver, x6_nlgeom):
    res = x6_nlgeom[solver]
    # sliders free along their rails: the along-rail force is round-off of forces ~1 N
    assert np.abs(res.rail_force).max() < 1e-4
    assert np.abs(res.slider_force).max() > 0.1  # but the rails do hold them sideways


def test_rotated_pose_joints_follow_rigid_motion():
    pose = TABLE2_POSES[4]
    res = ek.fea.inverse(PLATFORM, pose, solver="opensees", nlgeom=True)
    target = ek.fea.rigid_joint_positions(PLATFORM, pose[None], nlgeom=True)[0]
    # 1e-5 mm: the bound; the stiff spokes give ≈ 6e-7 mm
    assert np.abs(res.upper_joints - target).max() <= 1e-5


@pytest.mark.parametrize("solver", SOLVERS)
def test_forward_linear_solvers_and_equilibrium(solver, linear_ik):
    s = linear_ik["calculix"].actuators[:2]
    fk = ek.fea.forward(PLATFORM, s, solver=solver, nlgeom=False)
    assert fk.poses.shape == (2, 6) and fk.max_von_mises.shape == (2, 6, 2)
    # platform free and unloaded: the chains' forces on the sliders balance (no gravity); 1e-4 N:
    # the .dat's 7 digits of forces ≈ 5 N
    assert np.abs(fk.slider_force.sum(axis=1)).max() < 1e-4
    assert fk.fit_residual.max() < 1e-5  # mm: upper joints move rigidly
    np.testing.assert_allclose(fk.actuators, s, atol=1e-6)  # mm: 7-digit output, stiff actuator beam
    # an unloaded platform relaxes from the held IK pose: x = 5.9961 mm (paper's FEA: 5.9957)
    assert fk.poses[0, 0] == pytest.approx(5.9961, abs=2e-4)
    # flexures 2 and 5 bend most (≈ 400 MPa at x = 6 mm)
    assert fk.max_von_mises[0, 1].max() == pytest.approx(401.5, rel=0.02)


def test_forward_solvers_agree_on_stress(linear_ik):
    s = linear_ik["calculix"].actuators[0]
    a = ek.fea.forward(PLATFORM, s, solver="calculix", nlgeom=False)
    b = ek.fea.forward(PLATFORM, s, solver="opensees", nlgeom=False)
    np.testing.assert_allclose(a.poses, b.poses, atol=1e-4)  # mm / deg (ry 0.0118°, solvers differ 0.1 %)
    # bricks vs Euler–Bernoulli section forces: measured 0.3 %
    np.testing.assert_allclose(a.max_von_mises, b.max_von_mises, rtol=0.01)


def test_keep_writes_deck(tmp_path):
    res = ek.fea.inverse(PLATFORM, np.zeros(6), solver="calculix", nlgeom=False, keep=tmp_path / "job")
    assert res.workdir == tmp_path / "job"
    assert (tmp_path / "job" / "elastokin.inp").is_file() and (tmp_path / "job" / "elastokin.dat").is_file()
    np.testing.assert_allclose(res.actuators, 0.0, atol=1e-9)


def test_non_converged_increment_is_solver_error():
    # a minimum increment of 0.9 cannot follow a 6 mm move: ccx gives up
    with pytest.raises(ek.SolverError, match="increment size smaller than minimum"):
        ek.fea.inverse(
            PLATFORM,
            X6,
            solver="calculix",
            nlgeom=True,
            increments=(1.0, 0.9, 1.0),
            max_increments=3,
            field_controls=(1e-9, 1e-9),
        )


def test_cli_json(capsys):
    import json

    from elastokin.cli import main

    assert (
        main(["fea", "ik", "--pose", "6", "0", "0", "0", "0", "0", "--linear", "--solver", "opensees", "--json"]) == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "opensees-linear" and len(out["pose"]) == 6
    assert out["actuators"][1] == pytest.approx(0.58206, abs=1e-5)


@pytest.mark.slow
def test_mesh_convergence_x6_nlgeom():
    spec = ek.fea.MeshSpec()
    a = ek.fea.inverse(PLATFORM, X6, nlgeom=True, mesh=spec).actuators
    b = ek.fea.inverse(PLATFORM, X6, nlgeom=True, mesh=spec.refined()).actuators
    # the bound, 0.01 µm; measured 0.0039 µm (0.2881055 → 0.2881094 mm)
    assert np.abs(a - b).max() < 1e-5


@pytest.mark.slow
def test_large_deflection_table2_solvers_agree():
    a = ek.fea.inverse(PLATFORM, TABLE2_POSES, solver="calculix", nlgeom=True)
    b = ek.fea.inverse(PLATFORM, TABLE2_POSES, solver="opensees", nlgeom=True)
    diff_um = np.abs(a.actuators - b.actuators).max(axis=1) * 1e3
    print("CalculiX − OpenSees, large deflection, per Table II pose [µm]:", np.round(diff_um, 3))
    assert diff_um.max() < 1.0  # µm, the bound (measured ≤ 0.70 µm at z = 6 mm)
    for res in (a, b):
        target = ek.fea.rigid_joint_positions(PLATFORM, TABLE2_POSES, nlgeom=True)
        assert np.abs(res.upper_joints - target).max() <= 1e-5


def test_parallel_workers_give_the_same_answer():
    """Splitting a batch over two solver processes changes nothing (elastic, path-independent)."""
    poses = np.array([[1.0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0], [0, 0, 0, 1.0, 0, 0]])
    one = ek.fea.inverse(PLATFORM, poses, solver="calculix", nlgeom=False)
    two = ek.fea.inverse(PLATFORM, poses, solver="calculix", nlgeom=False, workers=2)
    np.testing.assert_allclose(two.actuators, one.actuators, atol=1e-9)  # mm: same decks, same digits
    assert two.actuators.shape == (3, 6)
