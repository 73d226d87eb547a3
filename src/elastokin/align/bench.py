"""A simulated optical bench: a fibre on the platform, a waveguide facet, a power meter.

The fibre tip sits at the origin of the controller's command frame (the tool frame with
the pivot at the tip), its mode propagating along that frame's z axis.  The target (a
waveguide's facet) is fixed in the world at an unknown pose.  The power meter reads the
coupling of the two modes at the platform's **true** pose — the simulated machine's
equilibrium of its as-built platform, not what the controller believes — so parasitic
motion and model error cost power exactly as on a real bench.

A fibre **array** to a waveguide array: ``channels`` fibres at ``pitch`` along the fibre frame's
x axis, channel 1 at the frame's origin (the pivot), channel k at ``(k − 1) · pitch``; the target
array has the same layout along the target frame's x axis.  Each channel has its own power meter.

Units: poses mm and degrees; power W; time s (the simulated machine's clock).
"""

from __future__ import annotations

import math
import numpy as np

from ..errors import ConfigError, LimitError
from ..motion import Frames, Transform
from .coupling import GaussianCoupling

__all__ = ["SimulatedBench", "fibre_frames"]


class SimulatedBench:
    """Fibre-to-waveguide coupling on a simulated compliant platform.

    Parameters
    ----------
    device : elastokin.device.Controller
        The controller, whose axes are an :class:`elastokin.device.SimulatedPlatform`.  Its
        frames must put the pivot at the fibre tip (the command frame is the fibre's
        frame); see :func:`fibre_frames`.
    coupling : GaussianCoupling
        The two modes; its ``gap`` is ignored (the gap is the target's z in the fibre frame).
    target_pose : array_like, shape (6,)
        The target facet's pose in the fibre frame at the controller's current pose, mm and
        degrees: ``(0, 0, g, 0, 0, 0)`` is perfectly aligned at a gap of ``g`` mm.
    power_noise : float
        Relative standard deviation of a reading (0.001 = 0.1 %).
    dark_power : float
        Reading with no light, W.
    detector_bandwidth : float
        −3 dB bandwidth of the power meter (first-order low-pass), Hz.
    source_power : float
        Power launched into the fibre, W.
    seed : int or None
        Seed of the reading noise.
    channels : int
        Number of channels of the fibre and the waveguide array (default 1: a single fibre).
    pitch : float
        Distance between neighbouring channels of both arrays, mm (default 0.127, the common
        fibre-array pitch); channel k sits at ``(k − 1) · pitch`` along the fibre frame's x axis
        (and along the target frame's x axis), channel 1 at the pivot.
    """

    def __init__(
        self,
        device,
        coupling: GaussianCoupling,
        *,
        target_pose,
        power_noise: float = 1e-3,
        dark_power: float = 1e-9,
        detector_bandwidth: float = 1e4,
        source_power: float = 1e-3,
        seed=None,
        channels: int = 1,
        pitch: float = 0.127,
    ):
        axes = device.axes
        if not hasattr(axes, "true_pose"):
            raise ConfigError(
                "SimulatedBench needs a controller whose axes are a SimulatedPlatform (it reads the true pose)"
            )
        target_pose = np.asarray(target_pose, dtype=float)
        if target_pose.shape != (6,) or not np.isfinite(target_pose).all():
            raise ConfigError(f"target_pose must be 6 finite numbers (mm, deg), got {target_pose!r}")
        for name, value in (("power_noise", power_noise), ("dark_power", dark_power)):
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"{name} must be >= 0, got {value!r}")
        for name, value in (("detector_bandwidth", detector_bandwidth), ("source_power", source_power)):
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be positive, got {value!r}")
        if isinstance(channels, bool) or not isinstance(channels, (int, np.integer)) or channels < 1:
            raise ConfigError(f"channels must be a whole number >= 1, got {channels!r}")
        if not (isinstance(pitch, (int, float)) and math.isfinite(pitch) and pitch > 0):
            raise ConfigError(f"pitch must be a positive distance in mm, got {pitch!r}")
        self.channels, self.pitch = int(channels), float(pitch)
        #: the target's pose in the fibre frame at the start (as given), mm and degrees
        self.target_pose = target_pose.copy()
        #: lateral position of each channel in its own array's frame, shape (channels, 3), mm
        self._channel_xyz = np.zeros((self.channels, 3))
        self._channel_xyz[:, 0] = self.pitch * np.arange(self.channels)
        self.device, self.axes, self.coupling = device, axes, coupling
        self.power_noise, self.dark_power = float(power_noise), float(dark_power)
        self.detector_bandwidth, self.source_power = float(detector_bandwidth), float(source_power)
        self._rng = np.random.default_rng(seed)
        T_P_F = device.frames.T_P_C  # the fibre's frame on the platform
        self._R_P_F, self._p_P_F = np.array(T_P_F.rotation), np.array(T_P_F.translation)
        T_W_H = device.frames.work.inv()
        self._R_W_H, self._p_W_H = np.array(T_W_H.rotation), np.array(T_W_H.translation)
        R_H_F, p_H_F = self._fibre()
        T_F_target = Transform.from_pose(target_pose)
        self._R_H_target = R_H_F @ T_F_target.rotation
        self._p_H_target = p_H_F + R_H_F @ T_F_target.translation
        self._filtered = np.array([self._true_power(k) for k in range(1, self.channels + 1)])
        self._t_read = np.full(self.channels, axes.now())
        self.moves = 0
        self.samples = 0

    # -- the Bench protocol -------------------------------------------------------------------
    def pose(self) -> np.ndarray:
        """Commanded pose of the fibre tip (user frames of the controller), mm and degrees."""
        return np.asarray(self.device.target(), dtype=float)

    def now(self) -> float:
        return self.axes.now()

    def move_to(self, pose) -> None:
        """Checked point-to-point move; returns on target (simulated time passes)."""
        self.device.move(pose)
        self._run_until_settled()
        self.moves += 1

    def scan(self, path, rate: float, *, channel: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Stream ``path`` (shape (k, 6), user frames) at ``rate`` Hz, recording as it goes.

        Every setpoint is checked (solvable, stroke, flexure stress, slider speed) before
        anything moves; a scan that would violate a limit raises and moves nothing.

        Returns
        -------
        positions : ndarray, shape (k, 6)
            The pose read back at each servo period — encoders through the controller's
            forward kinematics, as a real controller records it (not the truth) — mm, deg.
        powers : ndarray, shape (k,)
            The power of ``channel`` (1 … :attr:`channels`) read at the same instants, W.
        """
        self._check_channel(channel)
        path = np.asarray(path, dtype=float)
        if path.ndim != 2 or path.shape[1] != 6 or len(path) == 0:
            raise ConfigError(f"a scan path must have shape (k, 6), got {path.shape}")
        c = self.device
        if np.abs(path[0] - self.pose()).max() > 1e-9:
            self.move_to(path[0])  # approach point to point, then stream
        c.stream(path, rate)
        powers = np.empty(len(path))
        positions = np.empty((len(path), 6))
        dt = 1.0 / rate
        for k in range(len(path)):
            if k:
                self.axes.sleep(dt)
                c.tick()
            positions[k] = self._read_back()
            powers[k] = self._read(channel)
        self.samples += len(path)
        return positions, powers

    def power(self, samples: int = 1, *, channel: int = 1) -> float:
        """Mean of ``samples`` readings of ``channel`` at the current position, one per 100 µs, W."""
        self._check_channel(channel)
        readings = np.empty(int(samples))
        for k in range(readings.size):
            self.axes.sleep(1e-4)
            readings[k] = self._read(channel)
        self.samples += readings.size
        return float(readings.mean())

    # -- the truth (what a routine never sees) ----------------------------------------------------
    def relative_pose(self) -> np.ndarray:
        """The target's true pose in the fibre's frame now, mm and degrees."""
        R, p = self._fibre()
        return Transform(rotation=R.T @ self._R_H_target, translation=R.T @ (self._p_H_target - p)).as_pose()

    def fibre_tip(self) -> np.ndarray:
        """True position of the fibre tip in the home frame, shape (3,), mm."""
        return self._fibre()[1]

    def optimum_power(self, channel: int = 1) -> float:
        """Power of ``channel`` at perfect lateral and angular alignment at its current gap, W."""
        gap_um = self._misalignment(channel)[2]
        return self.source_power * float(self.coupling.efficiency(gap=max(gap_um, 0.0)))

    def alignment_error(self, channel: int = 1) -> tuple[float, float]:
        """True lateral error (nm) and angle between the two optical axes (µrad) of ``channel`` now.

        The lateral error is the distance from the lateral position of maximum coupling at
        the present tilt and gap (:meth:`GaussianCoupling.best_offset`) — with the axes
        tilted by θ, that optimum is off the source's axis by θ · gap · w_t² / (w_s² + w_t²).
        """
        offset_um, tilt, gap_um = self._misalignment(channel)
        best = self.coupling.best_offset(tilt, gap_um)
        angle = math.atan(math.hypot(math.tan(tilt[0]), math.tan(tilt[1])))
        return 1e3 * float(np.linalg.norm(offset_um - best)), 1e6 * angle

    # -- internals ----------------------------------------------------------------------------------
    def _fibre(self) -> tuple[np.ndarray, np.ndarray]:
        """The fibre frame in the home frame at the true pose: rotation (3, 3), origin (3,) mm."""
        q = self.axes.true_pose()
        R_H_P = _rotation(q[3:])
        return R_H_P @ self._R_P_F, q[:3] + R_H_P @ self._p_P_F

    def _read_back(self) -> np.ndarray:
        """The commanded-frame pose the controller computes from its encoders, mm and deg."""
        q = self.device.encoder_pose()
        R_H_P = _rotation(q[3:])
        R = self._R_W_H @ R_H_P @ self._R_P_F
        p = self._p_W_H + self._R_W_H @ (q[:3] + R_H_P @ self._p_P_F)
        return np.concatenate([p, _angles(R)])

    def rotation_error(self) -> float:
        """True angle of the target array about the fibre's optical axis (rz of the relative pose), µrad."""
        return 1e6 * math.radians(float(self.relative_pose()[5]))

    def _check_channel(self, channel) -> None:
        if not (isinstance(channel, (int, np.integer)) and 1 <= channel <= self.channels):
            raise ConfigError(f"channel must be 1 … {self.channels} (the bench has {self.channels}), got {channel!r}")

    def _misalignment(self, channel: int = 1) -> tuple[np.ndarray, np.ndarray, float]:
        """Offset (µm), tilt (rad) and gap (µm) of target channel k in fibre channel k's frame, now."""
        R, p = self._fibre()
        c = self._channel_xyz[channel - 1]
        position = R.T @ (self._p_H_target + self._R_H_target @ c - p) - c
        axis = R.T @ self._R_H_target[:, 2]
        tilt = np.array([math.atan2(axis[0], axis[2]), math.atan2(axis[1], axis[2])])
        return 1e3 * position[:2], tilt, 1e3 * float(position[2])

    def _true_power(self, channel: int = 1) -> float:
        offset_um, tilt, gap_um = self._misalignment(channel)
        if gap_um <= 0.0:
            raise LimitError(
                f"the fibre tip would touch the target facet (gap {gap_um:.3g} µm); "
                "back off along the optical axis first"
            )
        return self.source_power * float(self.coupling.efficiency(offset_um, tilt, gap_um))

    def _read(self, channel: int = 1) -> float:
        """One reading of ``channel``: its true power through the detector's low-pass, dark power and noise."""
        k = channel - 1
        t = self.axes.now()
        alpha = 1.0 - math.exp(-2.0 * math.pi * self.detector_bandwidth * max(t - self._t_read[k], 0.0))
        self._filtered[k] += alpha * (self._true_power(channel) - self._filtered[k])
        self._t_read[k] = t
        return float((self._filtered[k] + self.dark_power) * (1.0 + self.power_noise * self._rng.standard_normal()))

    def _run_until_settled(self, timeout: float = 60.0) -> None:
        if not self.device.wait(timeout):
            raise LimitError(f"the move did not settle within {timeout} s (simulated)")


def fibre_frames(tool_pose=(0.0, 0.0, 10.0, 0.0, 0.0, 0.0)) -> Frames:
    """Frames with the fibre tip as tool origin and pivot, and the work frame on it at home.

    Parameters
    ----------
    tool_pose : array_like, shape (6,)
        The fibre tip's frame on the platform (z along the fibre's optical axis), pose in
        the platform frame P, mm and degrees.  Default: 10 mm above P, pointing up.

    Returns
    -------
    Frames
        User poses are then the fibre tip's pose relative to where it is at home: x, y
        lateral, z along the optical axis, rx, ry tilt about the tip.
    """
    tool = Transform.from_pose(tool_pose)
    return Frames(work=tool, tool=tool)


def _rotation(angles_deg) -> np.ndarray:
    """``Rz · Ry · Rx`` from fixed-axis angles in degrees (docs/conventions.md), one pose.

    Written out (not :func:`elastokin.transforms.rotation_matrix`): the bench evaluates it
    once per power reading, and SciPy's general path costs ~20× more for a single rotation.
    """
    cx, cy, cz = (math.cos(math.radians(a)) for a in angles_deg)
    sx, sy, sz = (math.sin(math.radians(a)) for a in angles_deg)
    return np.array(
        [
            [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
            [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
            [-sy, cy * sx, cy * cx],
        ]
    )


def _angles(R) -> np.ndarray:
    """Fixed-axis angles (rx, ry, rz) in degrees of ``R = Rz · Ry · Rx`` (|ry| < 90°)."""
    return np.degrees(
        [math.atan2(R[2, 1], R[2, 2]), -math.asin(max(-1.0, min(1.0, R[2, 0]))), math.atan2(R[1, 0], R[0, 0])]
    )
