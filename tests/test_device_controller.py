"""Simulated sliders and the controller in simulated time (deterministic, fast)."""

import numpy as np
import pytest

import elastokin as ek
from elastokin.device import Axes, Controller, SimulatedPlatform, as_built_platform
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


#: the as-built errors of the issue: joints ±20 µm, rails ±0.5 mrad, flexure diameters ±0.4 %
AS_BUILT = dict(joint=0.020, rail=0.5e-3, diameter=0.004, seed=14)
TOOL = np.array([0.0, 0.0, 100.0])  # mm above P: e.g. a fibre tip on the platform
POSES = np.array([[6, 0, 0, 0, 0, 0], [0, 6, 0, 0, 0, 0], [4, 4, 0, 0, 0, 2], [0, 0, 0, 3, 0, 0]], float)


def _misses(believed, as_built, poses):
    """Commanded minus interferometer reading (x, y, z) after each move, µm; and the encoder pose."""
    sim, ctl = _rig(believed, as_built)
    laser = sim.interferometer(("x", "y", "z"), noise=1e-6)  # 1 nm rms
    truth = sim.pose_sensor()
    out, reported, tool = [], [], []
    for pose in poses:
        ctl.move(pose)
        assert ctl.wait(timeout=10.0)
        out.append((laser.read() - pose[:3]) * 1e3)
        reported.append(ctl.position())
        q = truth.read()  # a point TOOL mm from P on the platform, true minus commanded, µm
        tool.append((q[:3] + rotation_matrix(q[3:]) @ TOOL - pose[:3] - rotation_matrix(pose[3:]) @ TOOL) * 1e3)
    return np.array(out), np.array(reported), np.array(tool)


def test_interferometer_shows_the_nominal_controller_missing_the_as_built_platform(platform, tmp_path):
    as_built = as_built_platform(platform, **AS_BUILT)
    nominal_miss, reported, tool_miss = _misses(platform, as_built, POSES)
    # half-closed loop: the controller believes it arrived (encoders through its own FK) ...
    np.testing.assert_allclose(reported, POSES, atol=1e-5)
    # ... but the platform is elsewhere: where the as-built platform's equilibrium puts it for the
    # nominal setpoints, computed statically without the device (streaming, sliders, encoders add
    # only the encoder quantum: 0.5 nm × FK gain < 3) ...
    nl_nominal, nl_built = ek.NonlinearModel(platform), ek.NonlinearModel(as_built)
    static = (nl_built.forward(nl_nominal.inverse(POSES))[:, :3] - POSES[:, :3]) * 1e3
    np.testing.assert_allclose(nominal_miss, static, atol=0.01)
    # ... and, to first order in the errors, as the linear model of both predicts (its second-order
    # terms are ≈ 25 % of a few-µm miss here: 1 µm)
    lin_nominal, lin_built = ek.LinearModel(platform), ek.LinearModel(as_built)
    predicted = (lin_built.forward(lin_nominal.inverse(POSES))[:, :3] - POSES[:, :3]) * 1e3
    np.testing.assert_allclose(nominal_miss, predicted, atol=1.0)
    assert np.linalg.norm(nominal_miss, axis=1).max() > 2.0  # µm at P: far above the 1 nm instrument noise
    assert np.linalg.norm(tool_miss, axis=1).max() > 10.0  # µm at the tool point: the ≈0.2 mrad tilt error

    # the controller that knows the as-built platform exactly misses only by the encoder quantum
    # through the FK: 0.5 nm × gain < 3, plus 1 nm noise.  Its platform file is used as is.
    path = tmp_path / "as-built.toml"
    path.write_text(as_built.to_toml())
    exact_miss, _, exact_tool = _misses(ek.load_platform(path), as_built, POSES)
    assert np.abs(exact_miss).max() < 0.01 and np.abs(exact_tool).max() < 0.01  # µm


def test_calibrated_controller_misses_by_its_calibration_error(platform, tmp_path):
    """The controller with the platform ek.calibrate identified from 40 noisy full-pose readings
    of the machine (0.05 µm, 1 µrad): its miss is the calibration's error, far below the nominal's."""
    as_built = as_built_platform(platform, **AS_BUILT)
    plan = ek.calibration_poses(platform, 40, within=(6.0, 3.0), seed=2)
    rng = np.random.default_rng(2)
    sigma = np.array([5e-5] * 3 + [np.degrees(1e-6)] * 3)
    readings = ek.NonlinearModel(as_built).forward(plan.actuators) + rng.normal(0.0, 1.0, (40, 6)) * sigma
    cal = ek.calibrate(
        platform,
        ek.Measurements(plan.actuators, readings),
        parameters="geometry+stiffness",
        sigma_translation=5e-5,
        sigma_rotation=np.degrees(1e-6),
    )
    path = tmp_path / "calibrated.toml"
    path.write_text(cal.platform.to_toml())
    calibrated_miss, _, calibrated_tool = _misses(ek.load_platform(path), as_built, POSES)
    nominal_miss, _, _ = _misses(platform, as_built, POSES)
    assert np.linalg.norm(calibrated_miss, axis=1).max() < 0.5  # µm, the calibration's error
    assert np.linalg.norm(calibrated_miss, axis=1).max() * 10 < np.linalg.norm(nominal_miss, axis=1).max()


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
