"""Trajectories: geometry at the servo rate, limits at every sample, setpoints, refusal, CSV."""

import numpy as np
import pytest

import elastokin as ek
from elastokin.motion import MotionLimits, time_parametrize
from elastokin.motion.trajectory import CSV_HEADER

LIMITS = MotionLimits(velocity=(4.0, 3.0, 5.0, 2.0, 2.0, 6.0), acceleration=(40.0, 20.0, 50.0, 10.0, 30.0, 60.0))


def assert_within_limits(tp, limits, rate):
    """Analytic rates and finite differences of the sampled poses, at every sample."""
    v, a = np.array(limits.velocity), np.array(limits.acceleration)
    assert np.all(np.abs(tp.velocities) <= v * (1 + 1e-12))
    assert np.all(np.abs(tp.accelerations) <= a * (1 + 1e-12))
    dq = np.diff(tp.poses, axis=0) * rate  # mean velocity over a period: bounded by the max
    assert np.all(np.abs(dq) <= v * (1 + 1e-9))
    ddq = np.diff(tp.poses, 2, axis=0) * rate**2  # weighted mean of the acceleration
    assert np.all(np.abs(ddq) <= a + 1e-5)  # round-off: 1e-16 · 10 mm / (1 ms)² ≈ 1e-9 mm/s²


def test_circle_at_servo_rate_reproduces_its_geometry():
    center = np.array([1.0, -2.0, 0.5, 0.1, 0.0, 0.2])
    tp = time_parametrize(ek.circle(6.0, plane="xy", center=center), LIMITS, rate=1000)
    k = np.arange(len(tp.times))
    np.testing.assert_array_equal(tp.times, k / 1000)  # the servo grid exactly
    d = tp.poses - center
    assert np.abs(np.hypot(d[:, 0], d[:, 1]) - 6.0).max() < 1e-9  # mm
    assert np.abs(d[:, 2:]).max() == 0.0
    np.testing.assert_allclose(tp.poses[0], center + [6, 0, 0, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(tp.poses[-1], tp.poses[0], atol=1e-12)
    # the whole circle is covered: polar angle runs 0 → 2π monotonically
    phi = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    assert np.all(np.diff(phi) >= 0) and phi[-1] == pytest.approx(2 * np.pi, abs=1e-12)
    assert_within_limits(tp, LIMITS, 1000)


@pytest.mark.parametrize("plane", ["yz", "zx", "rxry", ([1.0, 1.0, 0.0], [0.0, 0.0, 1.0])])
def test_circle_in_any_plane(plane):
    tp = time_parametrize(ek.circle(2.0, plane=plane), LIMITS, rate=1000)
    u, v = ek.motion.trajectory.plane_axes(plane)
    r = np.hypot(tp.poses @ u, tp.poses @ v)
    assert np.abs(r - 2.0).max() < 1e-9
    out_of_plane = tp.poses - np.outer(tp.poses @ u, u) - np.outer(tp.poses @ v, v)
    assert np.abs(out_of_plane).max() < 1e-12
    assert_within_limits(tp, LIMITS, 1000)


def test_arc_and_trapezoid_phases():
    tp = time_parametrize(ek.arc(5.0, 90.0), MotionLimits(velocity=2.0, acceleration=4.0), rate=500)
    np.testing.assert_allclose(tp.poses[-1], [0, 5, 0, 0, 0, 0], atol=1e-12)
    speed = np.linalg.norm(tp.velocities[:, :3], axis=1)
    assert speed[0] == 0 and speed[-1] == 0
    assert speed.max() == pytest.approx(2.0, rel=1e-2)  # cruises at the per-axis limit


def test_line_in_six_dof_respects_each_axis():
    tp = time_parametrize(ek.line([0, 0, 0, 0, 0, 0], [3.0, -2.0, 1.0, 1.0, -0.5, 2.0]), LIMITS, rate=1000)
    np.testing.assert_array_equal(tp.poses[-1], [3.0, -2.0, 1.0, 1.0, -0.5, 2.0])
    # straight in all six coordinates
    frac = tp.poses / np.array([3.0, -2.0, 1.0, 1.0, -0.5, 2.0])
    np.testing.assert_allclose(frac, np.repeat(frac[:, :1], 6, axis=1), atol=1e-12)
    assert_within_limits(tp, LIMITS, 1000)
    # some axis is at its limit while cruising (time-optimal for a trapezoid)
    assert np.max(np.abs(tp.velocities) / LIMITS.velocity) > 0.99


@pytest.mark.parametrize("speed", ["angular", "path"])
def test_spiral_constant_pitch_and_speed(speed):
    pitch, r0 = 0.5, 0.25
    tp = time_parametrize(
        ek.spiral(pitch, 3, start_radius=r0, speed=speed), MotionLimits(velocity=2.0, acceleration=20.0)
    )
    x, y = tp.poses[:, 0], tp.poses[:, 1]
    phi = np.unwrap(np.arctan2(y, x))
    assert np.abs(np.hypot(x, y) - (r0 + pitch * phi / (2 * np.pi))).max() < 1e-9  # Archimedean, mm
    assert phi[-1] == pytest.approx(6 * np.pi, abs=1e-9)
    sd = np.gradient(tp.sigma, tp.times)  # dσ/dt: constant while cruising
    plateau = np.isclose(sd, sd.max(), rtol=1e-9)
    assert plateau.sum() > len(sd) // 2
    if speed == "angular":
        rate = np.gradient(phi, tp.times)[plateau][2:-2]
    else:
        rate = np.linalg.norm(tp.velocities[plateau, :2], axis=1)
    assert np.ptp(rate) / rate.mean() < 1e-6
    assert_within_limits(tp, MotionLimits(velocity=2.0, acceleration=20.0), 1000)


def test_raster_is_a_serpentine_that_stops_at_corners():
    path = ek.raster(4.0, 2.0, 0.5)
    assert len(path.segments) == 2 * 5 - 1
    tp = time_parametrize(path, LIMITS)
    assert np.abs(tp.poses[:, 0]).max() == pytest.approx(2.0) and np.abs(tp.poses[:, 1]).max() == pytest.approx(1.0)
    corners = np.flatnonzero(np.r_[True, np.diff(tp.segment) != 0])
    assert np.all(tp.velocities[corners] == 0)
    np.testing.assert_allclose(tp.poses[corners[1]], [2.0, -1.0, 0, 0, 0, 0], atol=1e-12)
    assert_within_limits(tp, LIMITS, 1000)


def test_waypoints_pass_through_every_point():
    pts = np.array([[0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0], [1, 1, 0, 0.5, 0, 0], [0, 0, 0.2, 0, 0, 1]], float)
    tp = time_parametrize(ek.waypoints(pts), LIMITS)
    for p in pts:
        assert np.abs(tp.poses - p).max(axis=1).min() == 0.0
    assert_within_limits(tp, LIMITS, 1000)


def test_plan_gives_setpoints_of_the_model(platform):
    traj = ek.plan(ek.circle(3.0), platform, model="rigid", limits=LIMITS)
    np.testing.assert_allclose(traj.actuators, ek.RigidModel(platform).inverse(traj.platform_poses), atol=1e-12)
    assert traj.check.passed and traj.model == "rigid"
    assert traj.table().shape == (len(traj.times), 13)


def test_actuator_velocity_limit_holds_at_every_sample(platform):
    free = ek.plan(ek.circle(6.0), platform, model="linear")
    vmax = 0.6 * np.abs(free.actuator_velocities).max()
    limited = ek.plan(ek.circle(6.0), platform, model="linear", limits=MotionLimits(actuator_velocity=vmax))
    assert np.abs(limited.actuator_velocities).max() <= vmax
    assert np.abs(limited.actuator_velocities).max() > 0.95 * vmax  # not needlessly slow
    assert limited.duration > free.duration


def test_trajectory_violating_a_limit_is_refused_naming_the_first_sample(platform):
    path = ek.line(np.zeros(6), [14.0, 0, 0, 0, 0, 0])
    tp = time_parametrize(path)
    first = int(np.flatnonzero(~ek.check(platform, tp.poses, model="linear").ok)[0])
    with pytest.raises(ek.LimitError) as exc:
        ek.plan(path, platform, model="linear")
    msg = str(exc.value)
    assert f"first violating sample #{first} " in msg and "stroke" in msg and "refused" in msg


def test_trajectory_in_user_frames(platform):
    f = ek.Frames(pivot=[0, 0, 20.0]).zeroed()
    traj = ek.plan(ek.circle(2.0, plane="rxry"), platform, model="rigid", frames=f)
    np.testing.assert_allclose(traj.platform_poses, f.to_platform(traj.poses), atol=1e-15)
    # rotating about a pivot 20 mm above P swings P: |ΔP| ≈ 20 mm · angle
    assert np.abs(traj.platform_poses[:, :2]).max() == pytest.approx(20 * np.radians(2.0), rel=0.02)


def test_csv_round_trip(tmp_path, platform):
    traj = ek.plan(ek.circle(6.0, sweep=45.0), platform, model="linear")
    out = tmp_path / "track.csv"
    traj.to_csv(out)
    assert out.read_text().splitlines()[0] == ",".join(CSV_HEADER) == "t,x,y,z,rx,ry,rz,s1,s2,s3,s4,s5,s6"
    back = ek.read_trajectory_csv(out)
    np.testing.assert_array_equal(back.times, traj.times)
    np.testing.assert_array_equal(back.poses, traj.poses)
    np.testing.assert_array_equal(back.actuators, traj.actuators)


def test_bad_paths_and_limits():
    with pytest.raises(ek.ConfigError, match="plane"):
        ek.circle(1.0, plane="xx")
    with pytest.raises(ek.ConfigError, match="same pose"):
        ek.line(np.zeros(6), np.zeros(6))
    with pytest.raises(ek.ConfigError, match="join"):
        ek.line(np.zeros(6), [1, 0, 0, 0, 0, 0]).then(ek.circle(2.0))
    with pytest.raises(ek.ConfigError, match="velocity"):
        MotionLimits(velocity=-1.0)
    with pytest.raises(ek.ConfigError, match="radius"):
        ek.circle(0.0)


@pytest.mark.slow
def test_nonlinear_circle_with_stress_check(platform):
    from .test_motion_limits import with_strength

    strong = with_strength(platform, yield_strength=1000.0)
    model = ek.MODELS["nonlinear"](strong)
    traj = ek.plan(ek.circle(6.0), strong, model=model, limits=MotionLimits(actuator_velocity=4.0))
    assert "stress" in traj.check.checked and traj.check.passed
    assert np.abs(traj.actuator_velocities).max() <= 4.0
    np.testing.assert_allclose(traj.actuators[::500], model.inverse(traj.platform_poses[::500]), atol=1e-9)
