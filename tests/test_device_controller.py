"""Simulated sliders and the controller in simulated time (deterministic, fast).

The controller on an as-built machine is judged on OpenSees truths (tests/data/calibration),
not on the simulator's own model.
"""

from pathlib import Path

import numpy as np
import pytest

import elastokin as ek
from elastokin.device import Axes, Controller, SimulatedPlatform
from elastokin.device.simulated import evaluate_profile, trapezoid
from elastokin.transforms import rotation_matrix

RES = 1e-6  # encoder quantum, mm


# -- the trapezoidal slider ----------------------------------------------------------------------
@pytest.mark.parametrize("distance", [0.05, 3.0])  # triangular (never reaches v) and trapezoidal
def test_rest_to_rest_profile_is_the_textbook_trapezoid(distance):
    v, a = 2.0, 20.0
    segs = trapezoid(1.0, 0.0, 1.0 + distance, v, a)
    duration = sum(t for t, _ in segs)
    expected = distance / v + v / a if distance > v * v / a else 2 * np.sqrt(distance / a)
    assert duration == pytest.approx(expected, rel=1e-12)
    ts = np.linspace(0, duration, 401)
    x, vel = np.array([evaluate_profile(1.0, 0.0, segs, t)[:2] for t in ts]).T
    assert np.all(np.abs(vel) <= v * (1 + 1e-12)) and np.all(np.diff(x) >= -1e-15)
    assert np.abs(np.diff(vel) / np.diff(ts)).max() <= a * (1 + 1e-9)
    assert x[-1] == pytest.approx(1.0 + distance, abs=1e-12) and evaluate_profile(1.0, 0.0, segs, duration + 1)[2]


def test_profile_from_motion_brakes_then_returns():
    """Moving at +2 mm/s towards a target behind: brake (0.1 s, 0.1 mm), then back, to rest."""
    segs = trapezoid(0.0, 2.0, -0.5, 2.0, 20.0)
    assert segs[0] == pytest.approx((0.1, -20.0))
    x, v, done = evaluate_profile(0.0, 2.0, segs, 0.1)
    assert (x, v) == pytest.approx((0.1, 0.0), abs=1e-12) and not done
    end = sum(t for t, _ in segs)
    assert evaluate_profile(0.0, 2.0, segs, end)[:2] == pytest.approx((-0.5, 0.0), abs=1e-12)


def test_simulated_sliders_encoders_and_clock(platform):
    sim = SimulatedPlatform(platform, actuator_velocity=2.0, actuator_acceleration=20.0, seed=3)
    assert isinstance(sim, Axes)
    target = np.array([1.0, -0.5, 0.25, 0.0, 0.3, -1.2345678912])
    sim.move_to(target)
    np.testing.assert_array_equal(sim.on_target(), target == 0)  # slider 4 is already there
    sim.sleep(0.3)
    s, enc = sim.true_actuators(), sim.positions()
    assert np.all(np.abs(enc - s) <= RES / 2 + 1e-15)
    np.testing.assert_allclose(enc / RES, np.round(enc / RES), atol=1e-6)
    sim.sleep(0.6 + 2.0 / 20.0)  # 1.2345 mm at 2 mm/s: 0.617 + 0.1 s
    assert sim.on_target().all()
    np.testing.assert_array_equal(sim.true_actuators(), target)
    with pytest.raises(ek.LimitError, match="slider 2"):
        sim.move_to([0, 13, 0, 0, 0, 0])
    np.testing.assert_array_equal(sim.true_actuators(), target)


def test_step_noise_is_seeded_and_of_the_given_size(platform):
    ends = []
    for seed in (5, 5, 6):
        sim = SimulatedPlatform(platform, actuator_velocity=5.0, actuator_acceleration=50.0, step_noise=1e-4, seed=seed)
        for _ in range(50):
            sim.move_to(np.full(6, 0.5))
            sim.sleep(1.0)
        ends.append(sim.true_actuators() - 0.5)
    np.testing.assert_array_equal(ends[0], ends[1])
    assert not np.array_equal(ends[0], ends[2]) and np.abs(ends[2]).max() < 5e-4


# -- the controller --------------------------------------------------------------------------------
def _rig(believed, as_built, **kw):
    sim = SimulatedPlatform(as_built, actuator_velocity=10.0, actuator_acceleration=100.0)
    ctl = Controller(believed, sim, velocity=10.0, acceleration=100.0, servo_rate=250.0, **kw)
    return sim, ctl


def test_refused_move_moves_nothing(platform):
    sim, ctl = _rig(platform, platform, model="linear")
    ctl.move([1, 0, 0, 0, 0, 0])
    for _ in range(10):  # part of the way
        sim.sleep(0.01)
        ctl.tick()
    before, target = sim.true_actuators(), ctl.target()
    with pytest.raises(ek.LimitError, match="stroke"):
        ctl.move([30, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(sim.true_actuators(), before)
    np.testing.assert_array_equal(ctl.target(), target)
    assert ctl.wait()
    np.testing.assert_allclose(ctl.position(), [1, 0, 0, 0, 0, 0], atol=1e-5)


def test_stream_obeys_the_slider_speed(platform):
    """Every slider stays within its speed limit along a streamed move (sampled every 2 ms)."""
    sim, ctl = _rig(platform, platform, model="linear")
    ctl.move([6, 0, 0, 0, 0, 0])
    s_prev, t_prev, vmax = sim.true_actuators(), sim.now(), 0.0
    while not ctl.on_target():
        sim.sleep(0.002)
        ctl.tick()
        s = sim.true_actuators()
        vmax = max(vmax, np.abs(s - s_prev).max() / (sim.now() - t_prev))
        s_prev, t_prev = s, sim.now()
    assert vmax <= 10.0 * (1 + 1e-9)
    np.testing.assert_allclose(ctl.position(), [6, 0, 0, 0, 0, 0], atol=5e-6)


# -- the controller on an as-built machine whose truth is OpenSees --------------------------------
#: tests/data/calibration (scripts/make_calibration_data.py): the seeded as-built platform
#: (manufacturing.as_built_platform(hou-6pss, seed=13): joints ±20 µm, rails ±0.5 mrad, flexure
#: diameters ±0.4 %), its OpenSees large-deflection forward analysis (corotational beams, mesh 2×)
#: at 60 measured (noisy) and 20 held-out (noise-free) inputs.  The simulator's truth is the rod
#: model of that platform; the FEA is the independent truth the misses are judged on.
DATA = Path(__file__).parent / "data" / "calibration"
HELD_OUT = 5  # held-out rows driven to (each a move of up to ≈ 5 mm / 2.5°)
TOOL = np.array([0.0, 0.0, 100.0])  # mm above P: e.g. a fibre tip on the platform


@pytest.fixture(scope="module")
def fea_machine():
    """The as-built platform, and held-out rows: inputs ``s`` (mm) and the FEA-reached poses (mm, deg)."""
    held = ek.read_measurements(DATA / "holdout.csv")
    nominal = ek.load_platform("hou-6pss")
    # the rows whose commanded poses (nominal FK of the inputs, and the FEA pose) the controller
    # accepts: within the stroke and the flexures' stress limit
    fine = ek.check(nominal, ek.NonlinearModel(nominal).forward(held.actuators)).ok & ek.check(nominal, held.poses).ok
    rows = np.flatnonzero(fine)[:HELD_OUT]
    assert len(rows) == HELD_OUT
    return ek.load_platform(DATA / "as_built.toml"), held.actuators[rows], held.poses[rows]


def _drive(believed, truth, poses):
    """Move a controller that believes ``believed`` to each pose on the simulated machine ``truth``.

    Returns the true slider positions after each move (mm), the controller's reported poses and
    the simulated interferometer's x, y, z (mm; the rod model of ``truth``, 1 nm noise).
    """
    sim, ctl = _rig(believed, truth)
    laser = sim.interferometer(("x", "y", "z"), noise=1e-6)
    sliders, reported, read = [], [], []
    for pose in poses:
        ctl.move(pose)
        assert ctl.wait(timeout=10.0)
        sliders.append(sim.true_actuators())
        reported.append(ctl.position())
        read.append(laser.read())
    return np.array(sliders), np.array(reported), np.array(read)


def _fea_pose(truth, sliders, s_fea, q_fea):
    """The machine's true pose at ``sliders`` near held-out inputs ``s_fea`` where OpenSees reached ``q_fea``.

    ``q_fea + FK(sliders) − FK(s_fea)`` with the rod model of the true platform: only its
    *sensitivity* enters, over |sliders − s_fea| ≤ 15 µm; it agrees with the FEA's to ≈ 1e-5
    relative (the rod model reaches the FEA poses of the whole ±5 mm range to 0.02 µm), so this
    adds < 1e-3 µm.
    """
    model = ek.NonlinearModel(truth)
    return q_fea + model.forward(sliders) - model.forward(s_fea)


def _tool_um(pose, commanded):
    """|true − commanded| of the point TOOL mm from P on the platform, µm, per row."""
    t = [q[:3] + rotation_matrix(q[3:]) @ TOOL for q in pose]
    c = [q[:3] + rotation_matrix(q[3:]) @ TOOL for q in commanded]
    return 1e3 * np.linalg.norm(np.subtract(t, c), axis=1)


def test_nominal_controller_misses_the_fea_machine_as_the_fea_says(platform, fea_machine, tmp_path):
    """The nominal controller on the as-built machine: its misses come from the OpenSees truth.

    Commanded: ``FK_nominal(s_h)`` for held-out inputs ``s_h``, so the nominal controller drives
    the sliders to ``s_h`` (to the encoder quantum) and the machine goes where OpenSees says.
    """
    truth, s_h, q_fea = fea_machine
    commanded = ek.NonlinearModel(platform).forward(s_h)
    sliders, reported, read = _drive(platform, truth, commanded)
    # half-closed loop: the controller believes it arrived (encoders through its own FK) ...
    np.testing.assert_allclose(reported, commanded, atol=1e-5)
    np.testing.assert_allclose(sliders, s_h, rtol=0, atol=1e-6)  # mm: the encoder quantum
    # ... but the machine is where the FEA puts it: µm away at P, tens of µm at the tool point
    true = _fea_pose(truth, sliders, s_h, q_fea)
    miss_um = 1e3 * (true[:, :3] - commanded[:, :3])
    assert np.linalg.norm(miss_um, axis=1).max() > 2.0  # µm: far above the 1 nm instrument noise
    assert _tool_um(true, commanded).max() > 10.0  # µm: the ≈ 0.2 mrad tilt error, 100 mm out
    # the simulator's interferometer (the rod model of the true platform) reads the FEA's miss:
    # 0.05 µm = the data's FEA-vs-rod bound (2× mesh: ≤ 0.05 µm, docs/fea.md; measured 0.007 µm)
    np.testing.assert_allclose(1e3 * (read - commanded[:, :3]), miss_um, rtol=0, atol=0.05)
    # to first order the linear model of both predicts it (its second-order terms: ≈ 15 % of a few µm,
    # measured 0.44 µm)
    lin_nominal, lin_built = ek.LinearModel(platform), ek.LinearModel(truth)
    predicted = 1e3 * (lin_built.forward(lin_nominal.inverse(commanded))[:, :3] - commanded[:, :3])
    np.testing.assert_allclose(miss_um, predicted, rtol=0, atol=1.0)

    # the controller that knows the as-built platform (its file, used as is) misses the FEA machine
    # by the FEA-vs-rod floor only: 0.05 µm as above (measured 0.007 µm), and 0.1 µm at the tool
    # point (1 µrad × 100 mm of FEA-vs-rod tilt; measured 0.022 µm)
    path = tmp_path / "as-built.toml"
    path.write_text(truth.to_toml())
    sliders, _, _ = _drive(ek.load_platform(path), truth, commanded)
    true = _fea_pose(truth, sliders, s_h, q_fea)
    assert 1e3 * np.abs(true[:, :3] - commanded[:, :3]).max() < 0.05
    assert _tool_um(true, commanded).max() < 0.1


def test_calibrated_controller_misses_the_fea_machine_by_its_calibration_error(platform, fea_machine, tmp_path):
    """The controller with the platform ek.calibrate identified from 40 of the stored OpenSees
    readings (0.05 µm, 1 µrad noise), driven to held-out poses the FEA machine really reached:
    its miss is the calibration's error on a machine it does not model exactly."""
    truth, s_h, q_fea = fea_machine
    data = ek.read_measurements(DATA / "measurements.csv")
    cal = ek.calibrate(
        platform,
        ek.Measurements(data.actuators[:40], data.poses[:40]),
        parameters="geometry+stiffness",
        sigma_translation=5e-5,
        sigma_rotation=np.degrees(1e-6),
    )
    path = tmp_path / "calibrated.toml"
    path.write_text(cal.platform.to_toml())
    errors = {}
    for name, believed in (("calibrated", ek.load_platform(path)), ("nominal", platform)):
        sliders, _, _ = _drive(believed, truth, q_fea)
        errors[name] = 1e3 * np.linalg.norm(_fea_pose(truth, sliders, s_h, q_fea)[:, :3] - q_fea[:, :3], axis=1)
    # 0.2 µm: issue 27's target for a calibrated machine (measured 0.058 µm: the data's FEA truth is
    # in the fit's family of errors); the nominal controller misses by µm (measured 4.1 µm)
    assert errors["calibrated"].max() < 0.2
    assert errors["calibrated"].max() * 10 < errors["nominal"].max()


def test_streamed_circle_is_followed_and_stops_where_stopped(platform):
    """A planned circle streams at the servo rate; the sliders trail each setpoint by at most the
    trapezoid's lag (one period at the slider speed plus v²/2a); STP leaves everything still."""
    sim, ctl = _rig(platform, platform, model="linear")
    ctl.move([1, 0, 0, 0, 0, 0])
    assert ctl.wait()
    traj = ek.plan(
        ek.circle(1.0, plane="xy"),
        platform,
        model=ctl.model,
        frames=ctl.frames,
        limits=ek.MotionLimits(velocity=5.0, acceleration=50.0),
        rate=ctl.servo_rate,
    )
    with pytest.raises(ek.ConfigError, match="starts"):
        ctl.follow(ek.plan(ek.circle(2.0, plane="xy"), platform, model="linear", rate=ctl.servo_rate))
    too_fast = ek.plan(
        ek.circle(1.0, plane="xy"),
        platform,
        model="linear",
        rate=ctl.servo_rate,
        limits=ek.MotionLimits(velocity=50.0, acceleration=2000.0),
    )  # planned without slider limit
    with pytest.raises(ek.LimitError, match="slider . speed"):
        ctl.follow(too_fast)
    assert not ctl.moving
    ctl.follow(traj)
    t0, lag = sim.now(), 0.0
    speed = np.abs(np.diff(traj.actuators, axis=0)).max() * ctl.servo_rate
    for _ in range(len(traj.times) // 2):
        sim.sleep(1.0 / ctl.servo_rate)
        ctl.tick()
        due = traj.actuators[min(int(round((sim.now() - t0) * ctl.servo_rate)), len(traj.times) - 1)]
        lag = max(lag, np.abs(sim.true_actuators() - due).max())
    assert lag <= speed / ctl.servo_rate + speed**2 / (2 * 100.0) + 1e-9
    ctl.stop()
    held = sim.true_actuators()
    sim.sleep(1.0)
    ctl.tick()
    np.testing.assert_array_equal(sim.true_actuators(), held)
    assert not ctl.moving
