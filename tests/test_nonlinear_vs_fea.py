"""NonlinearModel against the large-deflection FEA references (OpenSees corotational, CalculiX NLGEOM).

Issue 4's accuracy targets:
* free-sliders IK vs OpenSees ``fea.inverse``: max |Δs| ≤ 0.2 µm;
* equilibrium IK fed to OpenSees ``fea.forward`` returns the pose within 0.2 µm and 2 µrad;
* both within 1 µm of CalculiX NLGEOM (bricks ≈ 0.5 % softer in the flexure-elastic part).

The default suite runs two representative poses against OpenSees; the full set (Table II,
their negatives and 20 seeded random poses within ±6 mm / ±3°) is marked ``slow`` and prints
per-pose differences with the linear and rigid models beside them.
"""

import math

import numpy as np
import pytest

import elastokin as ek
from elastokin import fea
from elastokin.paper import TABLE2_POSES

from .conftest import random_poses

from . import references


pytestmark = pytest.mark.fea

UM = 1e3  # mm → µm
URAD = math.pi / 180 * 1e6  # deg → µrad

#: OpenSees runs on the default mesh refined once: the default mesh's own discretisation error is
#: the size of the tolerances. Measured (second order, converging onto our model):
#: * forward, x = 6 mm, equilibrium IK inputs: rotation 2.06 / 0.51 / 0.14 µrad and position
#:   0.038 / 0.0095 / 0.0027 µm at 32 / 64 / 128 elements per flexure;
#: * inverse, free sliders, max |Δs|: 0.218 → 0.053 µm at (-2.69, -4.53, 4.92, -2.37, 1.16, -1.50),
#:   0.132 → 0.032 µm at z = 6 mm, from 32 to 64 elements.
REFERENCE_MESH = fea.MeshSpec().refined()

#: Tolerances of issue 4, mm and rad.
OPENSEES_S = 0.2e-3
OPENSEES_POSE = 0.2e-3
OPENSEES_ROT = 2e-6
CALCULIX_S = 1e-3


def _full_set():
    rng = np.random.default_rng(20261213)
    return np.r_[TABLE2_POSES, -TABLE2_POSES, random_poses(rng, 20)]


_need = references.need_solver


@pytest.fixture(scope="module")
def models(platform):
    return {
        "free": ek.NonlinearModel(platform, ik_mode="free-sliders"),
        "eq": ek.NonlinearModel(platform),
        "linear": ek.LinearModel(platform, actuator_compliance=math.inf),
        "rigid": ek.RigidModel(platform),
    }


def _report(title, poses, errors):
    print(f"\n{title}")
    for pose, row in zip(poses, errors):
        print(
            "  pose " + " ".join(f"{v:6.2f}" for v in pose) + " | " + " ".join(f"{k} {v:9.4f}" for k, v in row.items())
        )


#: Batches of 30 poses: two solver processes side by side, and time for a loaded machine.
BATCH = dict(workers=2, timeout=3600.0)


def _check_inverse(platform, models, poses, solver, tol, mesh=None):
    _need(solver)
    ref = fea.inverse(platform, poses, solver=solver, nlgeom=True, mesh=mesh, **BATCH).actuators
    rows = []
    for name in ("free", "linear", "rigid"):
        s = models[name].inverse(poses, check_limits=False)
        rows.append(np.abs(s - ref).max(axis=1) * UM)
    _report(
        f"free-sliders IK vs {solver} NLGEOM, max |Δs| µm (nonlinear, linear, rigid)",
        poses,
        [dict(zip(("nonlinear", "linear", "rigid"), r)) for r in zip(*rows)],
    )
    assert rows[0].max() <= tol * UM, f"max |Δs| = {rows[0].max():.3g} µm vs {solver}"


def _check_forward(platform, models, poses, solver, tol_pos, tol_rot, mesh=None, beside=True):
    """``beside``: also run the FEA forward of the linear model's inputs, for the printed table
    only (the full sets; the default suite's two poses assert the nonlinear inputs alone)."""
    _need(solver)
    s = models["eq"].inverse(poses, check_limits=False)
    s_lin = models["linear"].inverse(poses, check_limits=False) if beside else s[:0]
    if solver == "opensees" or not beside:  # one batch for both: OpenSees solves each row from
        # home, so the numbers are those of two calls, from half the solver processes
        both = fea.forward(platform, np.r_[s, s_lin], solver=solver, nlgeom=True, mesh=mesh, **BATCH).poses
        got, got_lin = both[: len(poses)], both[len(poses) :]
    else:  # CalculiX steps each row from the previous one: the batches as they were measured
        got = fea.forward(platform, s, solver=solver, nlgeom=True, mesh=mesh, **BATCH).poses
        got_lin = fea.forward(platform, s_lin, solver=solver, nlgeom=True, mesh=mesh, **BATCH).poses
    dpos = np.abs(got[:, :3] - poses[:, :3]).max(axis=1)
    drot = np.abs(got[:, 3:] - poses[:, 3:]).max(axis=1) * math.pi / 180
    rows = [{"pos": a * UM, "rot": b * 1e6} for a, b in zip(dpos, drot)]
    for row, c in zip(rows, np.abs(got_lin[:, :3] - poses[: len(got_lin), :3]).max(axis=1)):  # none unless beside
        row["lin pos"] = c * UM
    _report(
        f"equilibrium IK → {solver} forward: pose error (µm, µrad)" + (", linear inputs beside" if beside else ""),
        poses,
        rows,
    )
    assert dpos.max() <= tol_pos, f"position error {dpos.max() * UM:.3g} µm"
    assert drot.max() <= tol_rot, f"rotation error {drot.max() * 1e6:.3g} µrad"


# -- default suite: two representative poses ------------------------------------------------------
REPRESENTATIVE = np.array([[6.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 3.0, 3.0, 3.0]])


def test_free_sliders_vs_opensees(platform, models):
    _check_inverse(platform, models, REPRESENTATIVE, "opensees", OPENSEES_S, REFERENCE_MESH)


def test_equilibrium_ik_through_opensees_forward(platform, models):
    _check_forward(
        platform, models, REPRESENTATIVE, "opensees", OPENSEES_POSE, OPENSEES_ROT, REFERENCE_MESH, beside=False
    )


#: A dead wrench at P (N, N·mm, base frame): about a 0.5 kg payload 30 mm off P, with side loads.
#: The unloaded inputs would miss by 8–15 µm and 0.2–0.8 mrad under it (NonlinearModel), so the
#: tolerances below tell a wrong sign or point of application apart.
DEAD_WRENCH = np.array([5.0, -3.0, -20.0, 150.0, -100.0, 50.0])


def test_loaded_equilibrium_ik_through_opensees_forward(platform):
    """Loads: equilibrium IK under a dead wrench at P, fed to the OpenSees forward analysis
    with the same dead wrench (``wrench``), returns the pose (home, and x = 6 mm)."""
    _need("opensees")
    poses = np.array([np.zeros(6), REPRESENTATIVE[0]])
    loaded = ek.NonlinearModel(platform, wrench=DEAD_WRENCH)
    s = loaded.inverse(poses, check_limits=False)
    got = fea.forward(
        platform, s, solver="opensees", nlgeom=True, mesh=REFERENCE_MESH, wrench=DEAD_WRENCH, **BATCH
    ).poses
    np.testing.assert_allclose(got[:, :3], poses[:, :3], atol=OPENSEES_POSE)
    np.testing.assert_allclose(got[:, 3:] * math.pi / 180, poses[:, 3:] * math.pi / 180, atol=OPENSEES_ROT)
    unloaded = ek.NonlinearModel(platform).inverse(poses, check_limits=False)
    miss = loaded.forward(unloaded, check_limits=False) - poses
    assert np.abs(miss[:, :3]).max() > 20 * OPENSEES_POSE  # the load matters at these tolerances


# -- the full sets ----------------------------------------------------------------------------------
@pytest.mark.slow
def test_free_sliders_vs_opensees_full(platform, models):
    _check_inverse(platform, models, _full_set(), "opensees", OPENSEES_S, REFERENCE_MESH)


@pytest.mark.slow
def test_equilibrium_ik_through_opensees_forward_full(platform, models):
    _check_forward(platform, models, _full_set(), "opensees", OPENSEES_POSE, OPENSEES_ROT, REFERENCE_MESH)


@pytest.mark.slow
def test_free_sliders_vs_calculix(platform, models):
    _check_inverse(platform, models, _full_set(), "calculix", CALCULIX_S)


@pytest.mark.slow
def test_equilibrium_ik_through_calculix_forward(platform, models):
    _check_forward(platform, models, _full_set(), "calculix", CALCULIX_S, 10 * OPENSEES_ROT)
