"""The fit's machinery with the rigid model (fast): identifiability, frame gauge, robust loss, plan.

The as-built "machine" here is the rigid model of a seeded as-built platform, so the truth is
known exactly; the honest FEA-generated test is tests/test_calibration.py.
"""

import numpy as np
import pytest

import elastokin as ek
from elastokin.calibration import as_built, calibration_poses, instrument_reading
from elastokin.calibration.parameters import Parametrisation

NOMINAL = ek.load_platform("hou-6pss")
TRUTH = as_built(NOMINAL, 7)
SIGMA_T, SIGMA_R = 5e-5, np.degrees(1e-6)  # 0.05 µm, 1 µrad


def _data(n, seed, frame=np.zeros(6)):
    rng = np.random.default_rng(seed)
    q = np.hstack([rng.uniform(-4, 4, (n, 3)), rng.uniform(-2, 2, (n, 3))])
    s = ek.RigidModel(NOMINAL).inverse(q)
    reached = ek.RigidModel(TRUTH).forward(s)
    noise = rng.normal(size=(n, 6)) * np.r_[[SIGMA_T] * 3, [SIGMA_R] * 3]
    return s, reached, ek.Measurements(s, instrument_reading(reached, frame) + noise)


def test_as_built_platform_is_straight_and_within_the_tolerances():
    par = Parametrisation.of(NOMINAL, "geometry+stiffness")
    # reading the as-built parameters back and rebuilding gives the same platform
    values = Parametrisation.of(TRUTH, "geometry+stiffness").nominal
    rebuilt = par.platform_of(values)
    np.testing.assert_allclose(rebuilt.base_joints, TRUTH.base_joints, rtol=0, atol=1e-12)
    d = TRUTH.base_joints - NOMINAL.base_joints
    assert 0.01 < np.abs(d).max() <= 0.02 + 1e-12  # mm: ±20 µm
    tilt = np.arccos(np.clip(np.sum(TRUTH.directions * NOMINAL.directions, axis=1), -1, 1))
    assert 1e-4 < tilt.max() <= np.hypot(0.5e-3, 0.5e-3)  # rad: ±0.5 mrad about each axis
    span = np.linalg.norm(TRUTH.upper_joints_home - TRUTH.base_joints, axis=1)
    np.testing.assert_allclose(span, TRUTH.leg_lengths, rtol=0, atol=1e-12)  # straight at home


def test_rigid_truth_is_recovered_and_the_rail_zero_is_held():
    s, reached, data = _data(40, 1)
    res = ek.calibrate(NOMINAL, data, model="rigid", sigma_translation=SIGMA_T, sigma_rotation=SIGMA_R)
    assert res.converged
    # one combination per leg cannot be seen: the base joint along the rail (set by the leg length)
    zero = [u for u in res.unidentifiable if "no effect on the data" in u]
    assert len(zero) == 6
    rails = {f"leg{i}.base_{'y' if i in (2, 5) else 'x'}" for i in range(1, 7)}
    assert {u.split(" ")[0] for u in zero} == rails
    # residuals at the noise level; the leg lengths the data see are the truth's to ~nm
    assert res.residuals_after.rms["x"] < 2 * SIGMA_T
    assert res.residuals_after.rms["rz"] < 2 * SIGMA_R
    s2, reached2, _ = _data(20, 2)
    err = ek.RigidModel(res.platform).forward(s2) - reached2
    # 0.15 µm: 3× the measurement noise (40 poses determine 48 parameters to about the noise)
    assert np.abs(err[:, :3]).max() < 0.15e-3
    assert np.abs(ek.RigidModel(NOMINAL).forward(s2) - reached2)[:, :3].max() > 1e-3
    again = ek.platform_from_dict(__import__("tomllib").loads(res.platform.to_toml()))
    assert again.legs == res.platform.legs and again.home == res.platform.home


def test_instrument_frame_is_a_gauge_of_the_free_geometry():
    frame = np.array([0.05, -0.03, 0.02, 0.02, -0.01, 0.03])  # mm, deg
    s, reached, data = _data(40, 3, frame)
    plain = ek.calibrate(NOMINAL, data, model="rigid", sigma_translation=SIGMA_T, sigma_rotation=SIGMA_R)
    framed = ek.calibrate(
        NOMINAL, data, model="rigid", fit_frame=True, sigma_translation=SIGMA_T, sigma_rotation=SIGMA_R
    )
    # rotating / shifting the whole mechanism about P looks exactly like the instrument's offset:
    # six more combinations without effect, and the same fit
    zeros = [sum("no effect" in u for u in r.unidentifiable) for r in (plain, framed)]
    assert zeros == [6, 12]
    # both reproduce held-out readings: the plain platform is the machine as the instrument sees
    # it, the framed one needs its frame
    s2, reached2, _ = _data(20, 6)
    seen = instrument_reading(reached2, frame)
    for res in (plain, framed):
        assert res.converged
        got = instrument_reading(ek.RigidModel(res.platform).forward(s2), res.frame)
        assert np.abs(got - seen)[:, :3].max() < 0.15e-3  # mm, as above
    # the gauge is held at nominal, so the split is the minimum-norm one (frame scales 0.1 mm and
    # 0.05° are larger than the joints' 0.01 mm: the frame takes most): measured within 5 µm / 0.0042°
    assert np.all(np.abs(framed.frame - frame) < [0.01] * 3 + [0.008] * 3)
    assert not plain.frame.any()


def test_robust_loss_rejects_outliers():
    s, reached, data = _data(40, 4)
    q = data.poses.copy()
    q[[3, 11, 25], 0] += 0.02  # three 20 µm blunders in x
    bad = ek.Measurements(s, q)
    s2, reached2, _ = _data(20, 5)
    errors = {}
    for loss in ("linear", "soft_l1"):
        res = ek.calibrate(NOMINAL, bad, model="rigid", loss=loss, sigma_translation=SIGMA_T, sigma_rotation=SIGMA_R)
        errors[loss] = np.abs(ek.RigidModel(res.platform).forward(s2) - reached2)[:, :3].max()
    assert errors["soft_l1"] < 0.1e-3  # mm
    assert errors["linear"] > 5 * errors["soft_l1"]


def test_plan_beats_random_poses_and_commands_nominal_inputs():
    plan = calibration_poses(NOMINAL, 30, model="rigid", seed=1)
    assert plan.poses.shape == plan.actuators.shape == (30, 6)
    assert np.abs(plan.poses[:, :3]).max() <= 5.0 and np.abs(plan.poses[:, 3:]).max() <= 2.5
    np.testing.assert_allclose(ek.RigidModel(NOMINAL).inverse(plan.poses), plan.actuators, atol=1e-9)
    rng = np.random.default_rng(1)
    q = np.hstack([rng.uniform(-5, 5, (30, 3)), rng.uniform(-2.5, 2.5, (30, 3))])
    q = q[ek.RigidModel(NOMINAL).solve_inverse(q).ok]
    # the same index for random poses: the planned set must see the parameters better
    from elastokin.calibration.fit import _Problem

    par = Parametrisation.of(NOMINAL)
    s = ek.RigidModel(NOMINAL).inverse(q)
    prob = _Problem(par, ek.Measurements(s, np.zeros_like(s)), ek.RigidModel, np.r_[[1e-4] * 6])
    sv = np.linalg.svd(prob.jacobian(par.nominal, prob.residual(par.nominal)), compute_uv=False)
    random_index = np.sum(np.log10(np.sqrt(1 + sv**2)))
    assert plan.observability > random_index + 1.0  # ≥ 10× in the product of singular values


@pytest.mark.slow
def test_paper_experiment_before_and_after():
    from elastokin.calibration.experiment import paper_experiment

    r = paper_experiment(NOMINAL)
    # the as-built errors are scaled to the paper's 19.8 µm at 6 mm (linear in the scale: 0.5 µm)
    assert r.error_before[-1] == pytest.approx(19.8e-3, abs=0.5e-3)
    assert r.calibration.converged
    assert r.error_after.max() < r.error_before.max() / 10  # measured 0.15 µm vs 19.7 µm
