"""Trajectories: geometric paths, their time parametrisation, and actuator setpoints.

Three steps, each a function returning a new immutable object:

1. **Path** — pure geometry in user-pose coordinates (mm, degrees; see
   :mod:`elastokin.motion.frames`): :func:`line`, :func:`circle` / :func:`arc`,
   :func:`spiral`, :func:`raster`, :func:`waypoints`.  A path is a sequence of segments,
   each a curve ``q(σ)``, ``σ ∈ [0, 1]``.
2. **Timing** — :func:`time_parametrize`: every segment runs rest to rest on a
   **trapezoidal** profile of σ (constant acceleration, cruise, constant deceleration;
   not jerk-limited), slow enough that every axis keeps its velocity and acceleration
   limit, ``|q_i′ σ̇| ≤ v_i`` and ``|q_i′ σ̈ + q_i″ σ̇²| ≤ a_i`` (bounded with the
   maxima of ``|q′|`` and ``|q″|`` along the segment; half the acceleration budget is
   reserved for the curvature term), and, given the slider rates ``|ds/dσ|``, every
   slider its speed limit.  Each segment's duration is rounded *up* to a whole number of
   servo periods (which only slows it), so samples fall on the servo grid
   ``t_k = k / rate`` and every segment ends exactly on its end point.
3. **Setpoints** — :func:`plan`: converts the timed poses to platform poses, checks
   every sample against every limit (:func:`elastokin.motion.limits.check`) and refuses
   the whole trajectory, naming the first violating sample, before solving for any
   setpoint; otherwise returns a :class:`Trajectory` with the actuator setpoints.

Straight lines are straight in all six pose coordinates (rotation angles interpolated
linearly).  Per-axis limits apply to the commanded (user-frame) coordinates.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path as FilePath

import numpy as np

from ..errors import ConfigError, LimitError
from ..platform import Platform
from ._model import resolve_model
from .frames import Frames
from .limits import DEFAULT_SAFETY_FACTOR, CheckResult, check

__all__ = [
    "MotionLimits", "Line", "Arc", "Spiral", "Path", "TimedPath", "Trajectory", "TrajectoryTable",
    "line", "circle", "arc", "spiral", "raster", "waypoints", "plane_axes",
    "time_parametrize", "plan", "read_trajectory_csv", "CSV_HEADER", "DEFAULT_RATE",
]

#: Servo rate, Hz.
DEFAULT_RATE = 1000.0
#: CSV columns: s, mm, mm, mm, deg, deg, deg, mm × 6.
CSV_HEADER = ("t", "x", "y", "z", "rx", "ry", "rz", "s1", "s2", "s3", "s4", "s5", "s6")
_AXES = ("x", "y", "z", "rx", "ry", "rz")
#: Share of the acceleration budget the curvature term may use at cruise speed.
CURVATURE_SHARE = 0.5
#: Points per turn (arcs, spirals) used to bound |q′| and |q″| along a segment.
_GRID_PER_TURN = 2048
#: Path continuity tolerance between segments, mm or degrees.
_JOIN_TOLERANCE = 1e-9


def _vec(x, n, name) -> tuple:
    a = np.asarray(x, dtype=float)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be {n} finite numbers, got {x!r}")
    return tuple(float(v) for v in a)


def _positive(x, name, allow_inf=False) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a positive number, got {x!r}") from None
    if not (v > 0 and (allow_inf or math.isfinite(v))):
        raise ConfigError(f"{name} must be a positive number, got {x!r}")
    return v


# ---------------------------------------------------------------------------------------------
# Limits
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MotionLimits:
    """Per-axis and per-slider limits of a trajectory.

    Parameters
    ----------
    velocity : float or array_like, shape (6,)
        ``|dq_i/dt|`` bound per user axis: mm/s for x, y, z and deg/s for rx, ry, rz
        (a scalar applies to all six).  ``inf`` leaves an axis unlimited.
    acceleration : float or array_like, shape (6,)
        ``|d²q_i/dt²|`` bound per axis: mm/s² and deg/s².
    actuator_velocity : float or array_like, shape (6,), or None
        ``|ds_j/dt|`` bound per slider, mm/s; None: not limited.
    """

    velocity: tuple = (5.0, 5.0, 5.0, 5.0, 5.0, 5.0)
    acceleration: tuple = (50.0, 50.0, 50.0, 50.0, 50.0, 50.0)
    actuator_velocity: tuple | None = None

    def __post_init__(self):
        for name in ("velocity", "acceleration", "actuator_velocity"):
            value = getattr(self, name)
            if value is None:
                continue
            a = np.broadcast_to(np.asarray(value, dtype=float), (6,)) if np.ndim(value) == 0 else np.asarray(value, dtype=float)
            if a.shape != (6,) or not np.all(a > 0) or np.isnan(a).any():
                raise ConfigError(f"MotionLimits.{name} must be a positive number or 6 positive numbers, got {value!r}")
            object.__setattr__(self, name, tuple(float(v) for v in a))


# ---------------------------------------------------------------------------------------------
# Segments and paths
# ---------------------------------------------------------------------------------------------
class _Segment:
    """A curve ``q(σ)``, ``σ ∈ [0, 1]``, in user-pose coordinates (mm, degrees)."""

    def evaluate(self, sigma):
        """``q, dq/dσ, d²q/dσ²`` at ``sigma``, each shape (n, 6) (mm or degrees per unit σ)."""
        raise NotImplementedError

    def _grid(self) -> int:
        return 3

    @property
    def start(self) -> np.ndarray:
        return self.evaluate(np.array([0.0]))[0][0]

    @property
    def end(self) -> np.ndarray:
        return self.evaluate(np.array([1.0]))[0][0]

    def derivative_bounds(self):
        """Per-axis ``max |dq/dσ|`` and ``max |d²q/dσ²|`` along the segment, each shape (6,)."""
        sigma = np.linspace(0.0, 1.0, self._grid())
        _, d1, d2 = self.evaluate(sigma)
        # a grid maximum of a smooth curve underestimates by O(h²); the sampled limits are verified
        return np.abs(d1).max(axis=0) * (1 + 1e-9), np.abs(d2).max(axis=0) * (1 + 1e-9)


@dataclass(frozen=True)
class Line(_Segment):
    """Straight in all six coordinates from ``start`` to ``end`` (mm, degrees), shape (6,) each."""

    p0: tuple
    p1: tuple

    def __post_init__(self):
        object.__setattr__(self, "p0", _vec(self.p0, 6, "line start"))
        object.__setattr__(self, "p1", _vec(self.p1, 6, "line end"))

    def evaluate(self, sigma):
        s = np.asarray(sigma, dtype=float)[:, None]
        a, b = np.array(self.p0), np.array(self.p1)
        d = b - a
        q = a + s * d
        q = np.where(s == 1.0, b, q)  # land on the end point exactly
        return q, np.broadcast_to(d, q.shape).copy(), np.zeros_like(q)


@dataclass(frozen=True)
class Arc(_Segment):
    """``q = c + r (cos θ u + sin θ v)``, ``θ = θ0 + σ Δθ``.

    Parameters
    ----------
    center : shape (6,)
        Centre, user pose (mm, degrees).
    radius : float
        In the unit of the plane's axes (mm, or degrees for a rotation plane).
    u, v : shape (6,)
        Orthonormal directions spanning the plane (θ = 0 along u, θ = 90° along v).
    start_angle, sweep : float
        θ0 and Δθ, degrees (sweep 360: a full circle; negative: clockwise from u to −v).
    """

    center: tuple
    radius: float
    u: tuple
    v: tuple
    start_angle: float = 0.0
    sweep: float = 360.0

    def __post_init__(self):
        object.__setattr__(self, "center", _vec(self.center, 6, "arc center"))
        object.__setattr__(self, "u", _vec(self.u, 6, "arc plane u"))
        object.__setattr__(self, "v", _vec(self.v, 6, "arc plane v"))
        object.__setattr__(self, "radius", _positive(self.radius, "radius"))
        if not (math.isfinite(self.sweep) and self.sweep != 0):
            raise ConfigError(f"arc sweep must be a non-zero angle in degrees, got {self.sweep!r}")

    def _grid(self):
        return max(65, int(_GRID_PER_TURN * abs(self.sweep) / 360.0) + 1)

    def evaluate(self, sigma):
        s = np.asarray(sigma, dtype=float)[:, None]
        d_theta = math.radians(self.sweep)
        th = math.radians(self.start_angle) + s * d_theta
        u, v, c, r = np.array(self.u), np.array(self.v), np.array(self.center), self.radius
        radial = np.cos(th) * u + np.sin(th) * v
        tangent = -np.sin(th) * u + np.cos(th) * v
        return c + r * radial, r * d_theta * tangent, -r * d_theta**2 * radial


@dataclass(frozen=True)
class Spiral(_Segment):
    """Archimedean spiral ``r = r0 + pitch · φ / 2π`` about ``center`` in the plane (u, v).

    Parameters
    ----------
    center, u, v : shape (6,)
        As for :class:`Arc`.
    pitch : float
        Radial growth per turn (the line spacing of the scan), plane units (mm or degrees).
    turns : float
        Number of turns, > 0.
    start_radius : float
        r0, plane units (0: start at the centre).
    start_angle : float
        Polar angle of the start, degrees.
    speed : {"angular", "path"}
        What is constant while cruising: the polar rate dφ/dt (σ ∝ φ) or the speed along
        the curve (σ ∝ arc length).
    """

    center: tuple
    u: tuple
    v: tuple
    pitch: float
    turns: float
    start_radius: float = 0.0
    start_angle: float = 0.0
    speed: str = "angular"

    def __post_init__(self):
        object.__setattr__(self, "center", _vec(self.center, 6, "spiral center"))
        object.__setattr__(self, "u", _vec(self.u, 6, "spiral plane u"))
        object.__setattr__(self, "v", _vec(self.v, 6, "spiral plane v"))
        object.__setattr__(self, "pitch", _positive(self.pitch, "spiral pitch"))
        object.__setattr__(self, "turns", _positive(self.turns, "spiral turns"))
        if not (math.isfinite(self.start_radius) and self.start_radius >= 0):
            raise ConfigError(f"spiral start_radius must be >= 0, got {self.start_radius!r}")
        if self.speed not in ("angular", "path"):
            raise ConfigError(f"spiral speed must be 'angular' or 'path', got {self.speed!r}")

    @property
    def _a(self) -> float:
        return self.pitch / (2.0 * math.pi)

    @property
    def _phi_end(self) -> float:
        return 2.0 * math.pi * self.turns

    def _arclength(self, phi):
        """S(φ) from φ = 0, plane units: F(ψ) − F(ψ0), ψ = r/a, F = a/2 (ψ√(1+ψ²) + asinh ψ)."""
        a = self._a

        def F(psi):
            return 0.5 * a * (psi * np.sqrt(1.0 + psi * psi) + np.arcsinh(psi))

        psi0 = self.start_radius / a
        return F(psi0 + phi) - F(psi0)

    @property
    def length(self) -> float:
        """Length of the curve, plane units."""
        return float(self._arclength(self._phi_end))

    def _phi_of_length(self, ell):
        a, r0, phi_end = self._a, self.start_radius, self._phi_end
        table = np.linspace(0.0, phi_end, 4097)
        phi = np.interp(ell, self._arclength(table), table)
        for _ in range(50):
            step = (self._arclength(phi) - ell) / np.sqrt(a * a + (r0 + a * phi) ** 2)
            phi = np.clip(phi - step, 0.0, phi_end)
            if np.all(np.abs(step) <= 1e-14 * (1.0 + phi_end)):
                break
        return phi

    def _grid(self):
        return max(257, int(_GRID_PER_TURN * self.turns) + 1)

    def evaluate(self, sigma):
        s = np.asarray(sigma, dtype=float)
        a, r0, phi_end = self._a, self.start_radius, self._phi_end
        if self.speed == "angular":
            phi = s * phi_end
            phi_s = np.full_like(phi, phi_end)
            phi_ss = np.zeros_like(phi)
        else:
            L = self.length
            phi = self._phi_of_length(s * L)
            phi = np.where(s == 1.0, phi_end, np.where(s == 0.0, 0.0, phi))
            g = np.sqrt(a * a + (r0 + a * phi) ** 2)
            phi_s = L / g
            phi_ss = -(L * L) * (r0 + a * phi) * a / g**4
        r = (r0 + a * phi)[:, None]
        th = (math.radians(self.start_angle) + phi)[:, None]
        u, v, c = np.array(self.u), np.array(self.v), np.array(self.center)
        radial = np.cos(th) * u + np.sin(th) * v
        tangent = -np.sin(th) * u + np.cos(th) * v
        q_p = a * radial + r * tangent
        q_pp = 2.0 * a * tangent - r * radial
        return (c + r * radial, q_p * phi_s[:, None],
                q_pp * phi_s[:, None] ** 2 + q_p * phi_ss[:, None])


@dataclass(frozen=True)
class Path:
    """A continuous sequence of segments, in user-pose coordinates (mm, degrees).

    Parameters
    ----------
    segments : tuple of Line, Arc or Spiral
        Each starts where the previous one ends (to 1e-9 mm or degrees).
    name : str
        What generated it (for reports).
    """

    segments: tuple
    name: str = "path"

    def __post_init__(self):
        segs = tuple(self.segments)
        if not segs:
            raise ConfigError("a path needs at least one segment of non-zero length")
        for k in range(1, len(segs)):
            gap = np.abs(segs[k].start - segs[k - 1].end).max()
            if gap > _JOIN_TOLERANCE:
                raise ConfigError(
                    f"path segment {k} starts {gap:.3g} (mm or deg) away from where segment {k - 1} ends; "
                    "segments must join (add a line between them)"
                )
        object.__setattr__(self, "segments", segs)

    @property
    def start(self) -> np.ndarray:
        return self.segments[0].start

    @property
    def end(self) -> np.ndarray:
        return self.segments[-1].end

    def then(self, other: "Path") -> "Path":
        """This path followed by ``other`` (which must start where this one ends)."""
        return Path(self.segments + other.segments, name=f"{self.name}+{other.name}")

    def sample(self, n: int = 200) -> np.ndarray:
        """Poses at ``n`` evenly spaced σ per segment (geometry only), shape (m, 6)."""
        sig = np.linspace(0.0, 1.0, n)
        return np.concatenate([s.evaluate(sig)[0] for s in self.segments])


def plane_axes(plane) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal in-plane directions ``(u, v)``, each shape (6,), from a plane description.

    Parameters
    ----------
    plane : str or pair of array_like
        Two axis names, e.g. ``"xy"``, ``"zx"``, ``"yz"``, ``"rxry"`` (both translations
        or both rotations; θ = 0 along the first, 90° along the second), or two vectors
        spanning the plane: 3-vectors (translation) or 6-vectors, orthonormalised in order.
    """
    if isinstance(plane, str):
        names = re.findall(r"r?[xyz]", plane.replace(" ", "").replace(",", "").replace("-", "").lower())
        if len(names) != 2 or "".join(names) != plane.replace(" ", "").replace(",", "").replace("-", "").lower() \
                or names[0] == names[1] or names[0].startswith("r") != names[1].startswith("r"):
            raise ConfigError(
                f"plane {plane!r} must name two different axes of one kind, e.g. 'xy', 'xz', 'yz' "
                "or 'rxry'; or give two vectors spanning it"
            )
        u, v = np.zeros(6), np.zeros(6)
        u[_AXES.index(names[0])] = 1.0
        v[_AXES.index(names[1])] = 1.0
        return u, v
    try:
        a, b = (np.asarray(x, dtype=float) for x in plane)
    except (TypeError, ValueError):
        raise ConfigError(f"plane must be a string like 'xy' or two vectors, got {plane!r}") from None
    if a.shape != b.shape or a.shape not in ((3,), (6,)):
        raise ConfigError(f"plane vectors must both have 3 (translation) or 6 components, got {a.shape} and {b.shape}")
    if a.shape == (3,):
        a, b = np.r_[a, 0, 0, 0], np.r_[b, 0, 0, 0]
    na = np.linalg.norm(a)
    if not na > 0:
        raise ConfigError("the first plane vector has zero length")
    u = a / na
    w = b - (b @ u) * u
    nw = np.linalg.norm(w)
    if not nw > 1e-12 * max(1.0, np.linalg.norm(b)):
        raise ConfigError("the plane vectors are parallel; give two independent directions")
    return u, w / nw


def _center(center) -> tuple:
    return (0.0,) * 6 if center is None else _vec(center, 6, "center")


def line(start, end) -> Path:
    """A straight move in all six coordinates.

    Parameters
    ----------
    start, end : array_like, shape (6,)
        User poses, mm and degrees.
    """
    seg = Line(start, end)
    if seg.p0 == seg.p1:
        raise ConfigError("line start and end are the same pose; a path needs non-zero length")
    return Path((seg,), name="line")


def circle(radius, *, plane="xy", center=None, start_angle=0.0, sweep=360.0) -> Path:
    """A circle (or an arc, ``sweep`` < 360°) about ``center`` in any plane.

    Parameters
    ----------
    radius : float
        mm (or degrees for a rotation plane such as ``"rxry"``).
    plane : str or pair of vectors
        See :func:`plane_axes`; default ``"xy"``.
    center : array_like, shape (6,), optional
        User pose of the centre; default zeros (home with the default frames).
    start_angle, sweep : float
        Degrees: where on the circle it starts (from the plane's first axis) and how far it goes.
    """
    u, v = plane_axes(plane)
    return Path((Arc(_center(center), radius, u, v, start_angle, sweep),),
                name="circle" if abs(sweep) == 360.0 else "arc")


def arc(radius, sweep, *, plane="xy", center=None, start_angle=0.0) -> Path:
    """An arc of ``sweep`` degrees; see :func:`circle`."""
    return circle(radius, plane=plane, center=center, start_angle=start_angle, sweep=sweep)


def spiral(pitch, turns, *, plane="xy", center=None, start_radius=0.0, start_angle=0.0, speed="angular") -> Path:
    """An Archimedean spiral scan outwards from ``center`` (constant pitch).

    Parameters
    ----------
    pitch : float
        Radial spacing between turns, mm (or degrees).
    turns : float
    plane, center, start_angle : see :func:`circle`
    start_radius : float
        Radius at the start, mm.
    speed : {"angular", "path"}
        Constant angular rate or constant speed along the curve while cruising.
    """
    u, v = plane_axes(plane)
    return Path((Spiral(_center(center), u, v, pitch, turns, start_radius, start_angle, speed),), name="spiral")


def raster(width, height, spacing, *, plane="xy", center=None) -> Path:
    """A serpentine (boustrophedon) area scan, stopping at each corner.

    Lines of length ``width`` along the plane's first axis, ``spacing`` apart along the
    second, covering ``height`` (rounded down to whole lines), centred on ``center``;
    starts at the (−, −) corner.

    Parameters
    ----------
    width, height, spacing : float
        mm (or degrees).
    plane, center : see :func:`circle`
    """
    width = _positive(width, "raster width")
    height = float(height)
    spacing = _positive(spacing, "raster line spacing")
    if not (math.isfinite(height) and height >= 0):
        raise ConfigError(f"raster height must be >= 0, got {height!r}")
    u, v = plane_axes(plane)
    c = np.array(_center(center))
    n_lines = int(math.floor(height / spacing + 1e-9)) + 1
    h = (n_lines - 1) * spacing
    points = []
    for k in range(n_lines):
        y = -0.5 * h + k * spacing
        xs = (-0.5 * width, 0.5 * width) if k % 2 == 0 else (0.5 * width, -0.5 * width)
        points += [c + x * u + y * v for x in xs]
    path = waypoints(points)
    return Path(path.segments, name="raster")


def waypoints(points) -> Path:
    """Straight moves through a sequence of user poses, stopping at each.

    Parameters
    ----------
    points : array_like, shape (m, 6)
        mm and degrees; repeated consecutive points are skipped.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 6 or len(p) < 2:
        raise ConfigError(f"waypoints must have shape (m, 6) with m >= 2, got shape {p.shape}")
    segs = [Line(a, b) for a, b in zip(p[:-1], p[1:]) if not np.array_equal(a, b)]
    return Path(tuple(segs), name="waypoints")


# ---------------------------------------------------------------------------------------------
# Timing
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False, repr=False)
class TimedPath:
    """A path sampled on the servo grid, with its analytic rates.

    Attributes
    ----------
    times : ndarray, shape (n,)
        ``k / rate``, s.
    poses : ndarray, shape (n, 6)
        User poses, mm and degrees.
    velocities, accelerations : ndarray, shape (n, 6)
        ``dq/dt`` (mm/s, deg/s) and ``d²q/dt²`` (mm/s², deg/s²) of the profile at each
        sample (where the acceleration jumps, the value of the phase the sample starts).
    segment : ndarray of int, shape (n,)
        Which path segment each sample belongs to (a junction sample: the later segment).
    sigma : ndarray, shape (n,)
        Segment parameter σ ∈ [0, 1].
    durations : ndarray, shape (n_segments,)
        s, each a whole number of servo periods.
    rate : float
        Hz.
    """

    path: Path
    limits: MotionLimits
    times: np.ndarray
    poses: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    segment: np.ndarray
    sigma: np.ndarray
    durations: np.ndarray
    rate: float

    def __repr__(self) -> str:
        return f"TimedPath({self.path.name!r}, samples={len(self.times)}, duration={self.duration:.6f} s, rate={self.rate:g} Hz)"

    @property
    def duration(self) -> float:
        """Total time, s."""
        return float(self.times[-1])


@dataclass(frozen=True)
class _Profile:
    """Rest-to-rest trapezoid of σ from 0 to 1, stretched in time by ``stretch``."""

    v: float  # peak σ-rate of the unstretched profile, 1/s
    a: float  # σ acceleration, 1/s²
    ta: float  # acceleration time, s
    T: float  # unstretched duration, s
    steps: int  # servo periods
    rate: float

    @classmethod
    def build(cls, v, a, rate, stretch=1.0):
        if v * v / a >= 1.0:  # triangular: never reaches v
            ta = math.sqrt(1.0 / a)
            v, T = a * ta, 2.0 * ta
        else:
            ta = v / a
            T = 1.0 / v + v / a
        steps = max(1, math.ceil(T * stretch * rate - 1e-9))
        return cls(v, a, ta, T, steps, rate)

    @property
    def stretch(self) -> float:
        return self.steps / (self.rate * self.T)

    def sample(self, k):
        """σ, dσ/dt, d²σ/dt² at samples ``k`` (servo periods from the segment start)."""
        lam = self.stretch
        tau = np.asarray(k, dtype=float) / self.rate / lam
        a, v, ta, T = self.a, self.v, self.ta, self.T
        acc = tau < ta
        dec = tau > T - ta
        rem = np.maximum(T - tau, 0.0)
        sig = np.where(acc, 0.5 * a * tau**2, np.where(dec, 1.0 - 0.5 * a * rem**2, 0.5 * a * ta**2 + v * (tau - ta)))
        sd = np.where(acc, a * tau, np.where(dec, a * rem, v))
        sdd = np.where(acc, a, np.where(dec, -a, 0.0))
        last = np.asarray(k) == self.steps
        sig = np.where(last, 1.0, np.clip(sig, 0.0, 1.0))
        sd = np.where(last, 0.0, sd)
        return sig, sd / lam, sdd / lam**2


def _rate_bounds(seg, limits: MotionLimits, actuator_rate=None):
    """Peak σ-rate and σ-acceleration that keep every axis (and slider) within its limits."""
    d1, d2 = seg.derivative_bounds()
    vel, acc = np.array(limits.velocity), np.array(limits.acceleration)
    moving = d1 > 0
    if not moving.any():
        raise ConfigError("a path segment has zero length; remove repeated points")
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.min(np.where(moving, vel / d1, np.inf))
        curved = d2 > 0
        if curved.any():
            v = min(v, float(np.min(np.where(curved, np.sqrt(CURVATURE_SHARE * acc / d2), np.inf))))
        if actuator_rate is not None and limits.actuator_velocity is not None:
            r = np.asarray(actuator_rate, dtype=float)
            ok = np.isfinite(r) & (r > 0)
            if ok.any():
                v = min(v, float(np.min(np.where(ok, np.array(limits.actuator_velocity) / r, np.inf))))
        a = float(np.min(np.where(moving, (acc - d2 * v * v) / d1, np.inf)))
    if not (math.isfinite(v) and v > 0 and a > 0):
        raise ConfigError(
            "no finite speed satisfies the velocity and acceleration limits on this segment; "
            f"check MotionLimits (velocity {limits.velocity}, acceleration {limits.acceleration})"
        )
    return v, a


def time_parametrize(path: Path, limits: MotionLimits | None = None, rate: float = DEFAULT_RATE, *,
                     actuator_rates=None) -> TimedPath:
    """Sample a path on the servo grid with trapezoidal rest-to-rest segments.

    Parameters
    ----------
    path : Path
    limits : MotionLimits, optional
        Default :class:`MotionLimits()` (5 mm/s, 5 deg/s, 50 mm/s², 50 deg/s²).
    rate : float
        Servo rate, Hz (default 1000).
    actuator_rates : array_like, shape (n_segments, 6), optional
        ``max |ds_j/dσ|`` per segment and slider, mm per unit σ (see :func:`plan`, which
        measures them); used with ``limits.actuator_velocity``.

    Returns
    -------
    TimedPath
        Every sample within the velocity and acceleration limits.
    """
    limits = limits or MotionLimits()
    rate = _positive(rate, "servo rate (Hz)")
    if actuator_rates is not None:
        actuator_rates = np.asarray(actuator_rates, dtype=float)
        if actuator_rates.shape != (len(path.segments), 6):
            raise ConfigError(f"actuator_rates must have shape ({len(path.segments)}, 6), got {actuator_rates.shape}")
    vel, acc = np.array(limits.velocity), np.array(limits.acceleration)
    chunks = []
    offset = 0
    durations = []
    for i, seg in enumerate(path.segments):
        v, a = _rate_bounds(seg, limits, None if actuator_rates is None else actuator_rates[i])
        prof = _Profile.build(v, a, rate)
        for _ in range(6):  # verify on the samples; stretch if a grid bound fell short
            k = np.arange(prof.steps + 1)
            sig, sd, sdd = prof.sample(k)
            q, d1, d2 = seg.evaluate(sig)
            qd = d1 * sd[:, None]
            qdd = d1 * sdd[:, None] + d2 * (sd**2)[:, None]
            ratio = max(float(np.max(np.abs(qd) / vel)), math.sqrt(float(np.max(np.abs(qdd) / acc))))
            if ratio <= 1.0:
                break
            prof = _Profile.build(prof.v, prof.a, rate, stretch=prof.stretch * ratio * (1 + 1e-12))
        else:  # pragma: no cover - the bounds are conservative up to O(h²)
            raise ConfigError("could not time the segment within the limits; report this as a bug")
        if i > 0:  # the junction sample (at rest) belongs to the later segment
            chunks[-1] = {key: val[:-1] for key, val in chunks[-1].items()}
        chunks.append(dict(k=k + offset, q=q, qd=qd, qdd=qdd, seg=np.full(k.size, i), sig=sig))
        offset += prof.steps
        durations.append(prof.steps / rate)
    cat = {key: np.concatenate([c[key] for c in chunks]) for key in chunks[0]}
    return TimedPath(
        path=path, limits=limits, times=cat["k"] / rate, poses=cat["q"], velocities=cat["qd"],
        accelerations=cat["qdd"], segment=cat["seg"], sigma=cat["sig"],
        durations=np.array(durations), rate=rate,
    )


# ---------------------------------------------------------------------------------------------
# Setpoints
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False, repr=False)
class Trajectory:
    """A checked trajectory and its actuator setpoints.

    Attributes
    ----------
    times : ndarray, shape (n,)
        s, on the servo grid.
    poses : ndarray, shape (n, 6)
        Commanded user poses, mm and degrees.
    platform_poses : ndarray, shape (n, 6)
        The same poses as platform poses (P from home; degrees about P).
    actuators : ndarray, shape (n, 6)
        Slider setpoints, mm.
    velocities, accelerations : ndarray, shape (n, 6)
        User-axis rates, mm/s and deg/s, mm/s² and deg/s².
    actuator_velocities : ndarray, shape (n, 6)
        Central differences of the setpoints, mm/s.
    timed : TimedPath
    check : CheckResult
        The limit check every sample passed.
    model : str
    frames : Frames
    """

    times: np.ndarray
    poses: np.ndarray
    platform_poses: np.ndarray
    actuators: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    actuator_velocities: np.ndarray
    timed: TimedPath
    check: CheckResult
    model: str
    frames: Frames = field(default_factory=Frames)

    def __repr__(self) -> str:
        return (f"Trajectory({self.timed.path.name!r}, model={self.model!r}, samples={len(self.times)}, "
                f"duration={self.duration:.6f} s, rate={self.rate:g} Hz)")

    @property
    def rate(self) -> float:
        return self.timed.rate

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def table(self) -> np.ndarray:
        """Columns of :data:`CSV_HEADER`, shape (n, 13): s, mm, deg, mm."""
        return np.column_stack([self.times, self.poses, self.actuators])

    def to_csv(self, path) -> None:
        """Write ``t,x,y,z,rx,ry,rz,s1..s6`` (s, mm, deg, mm), every number exactly (shortest round-trip repr).

        ``path`` may be ``"-"`` for standard output.
        """
        write_trajectory_csv(path, self.times, self.poses, self.actuators)

    def plot(self, path, title=None) -> None:
        """Save a figure of the pose and actuator traces against time (needs matplotlib)."""
        from .plotting import plot_trajectory

        plot_trajectory(self, path, title=title)


@dataclass(frozen=True, eq=False, repr=False)
class TrajectoryTable:
    """What a trajectory CSV holds: ``times (n,)`` s, ``poses (n, 6)`` mm/deg, ``actuators (n, 6)`` mm."""

    times: np.ndarray
    poses: np.ndarray
    actuators: np.ndarray

    def __repr__(self) -> str:
        return f"TrajectoryTable(samples={len(self.times)})"


def write_trajectory_csv(path, times, poses, actuators) -> None:
    """Write a trajectory CSV (header :data:`CSV_HEADER`); numbers as exact shortest repr."""
    import sys

    rows = np.column_stack([times, poses, actuators])
    text = ",".join(CSV_HEADER) + "\n" + "".join(",".join(map(repr, r)) + "\n" for r in rows.tolist())
    if str(path) == "-":
        sys.stdout.write(text)
    else:
        FilePath(path).write_text(text, encoding="utf-8")


def read_trajectory_csv(path) -> TrajectoryTable:
    """Read a CSV written by :meth:`Trajectory.to_csv` (header :data:`CSV_HEADER` first)."""
    p = FilePath(path)
    if not p.is_file():
        raise ConfigError(f"trajectory file {p} does not exist")
    lines = p.read_text(encoding="utf-8").splitlines()
    if not lines or tuple(h.strip() for h in lines[0].split(",")) != CSV_HEADER:
        got = lines[0] if lines else "<empty file>"
        raise ConfigError(f"{p}: expected the header {','.join(CSV_HEADER)}, got {got!r}")
    try:
        data = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:] if ln.strip()])
    except ValueError:
        raise ConfigError(f"{p}: a row holds something that is not a number") from None
    if data.ndim != 2 or data.shape[1] != len(CSV_HEADER):
        raise ConfigError(f"{p}: every row needs {len(CSV_HEADER)} numbers")
    return TrajectoryTable(data[:, 0], data[:, 1:7], data[:, 7:13])


def plan(
    path: Path,
    platform: Platform,
    *,
    model=None,
    frames: Frames | None = None,
    limits: MotionLimits | None = None,
    rate: float = DEFAULT_RATE,
    allowable: str = "yield",
    safety_factor: float = DEFAULT_SAFETY_FACTOR,
) -> Trajectory:
    """Time a path, check every sample against every limit, and solve the setpoints.

    Parameters
    ----------
    path : Path
        In user-pose coordinates of ``frames``.
    platform : Platform
    model : KinematicModel, str or None
        Default ``"nonlinear"`` if available, else ``"linear"``.
    frames : Frames, optional
        Default: user poses are platform poses.
    limits : MotionLimits, optional
    rate : float
        Servo rate, Hz.
    allowable, safety_factor :
        Flexure stress limit, see :func:`elastokin.motion.limits.check`.

    Returns
    -------
    Trajectory

    Raises
    ------
    LimitError
        Some sample violates a limit: the message names the first violating sample
        (number, time, pose, quantity and margin) and counts the rest.  No setpoints are
        returned.
    """
    mdl = resolve_model(platform, model)
    frames = frames or Frames()
    limits = limits or MotionLimits()
    timed = time_parametrize(path, limits, rate)
    vact = limits.actuator_velocity

    def run_check(tp):
        return check(platform, frames.to_platform(tp.poses), model=mdl, times=tp.times,
                     actuator_velocity=vact, allowable=allowable, safety_factor=safety_factor)

    result = run_check(timed)
    if vact is not None:
        for _ in range(4):
            bad = {name for name in result.checked if result.violated[name].any()}
            if bad != {"actuator_velocity"}:
                break
            timed = time_parametrize(path, limits, rate, actuator_rates=_actuator_rates(timed, result))
            result = run_check(timed)
    if not result.passed:
        raise LimitError(_refusal(result, timed))
    s = result.actuators
    return Trajectory(
        times=timed.times, poses=timed.poses, platform_poses=result.poses, actuators=s,
        velocities=timed.velocities, accelerations=timed.accelerations,
        actuator_velocities=np.gradient(s, timed.times, axis=0) if len(s) > 1 else np.zeros_like(s),
        timed=timed, check=result, model=mdl.name, frames=frames,
    )


def _actuator_rates(timed: TimedPath, result: CheckResult) -> np.ndarray:
    """``max |ds/dσ|`` per segment and slider from sampled setpoints, shape (n_segments, 6), mm."""
    s = result.actuators
    n_seg = len(timed.path.segments)
    out = np.zeros((n_seg, 6))
    # junction samples belong to the later segment; include the previous segment's end too
    for i in range(n_seg):
        idx = np.flatnonzero(timed.segment == i)
        if i + 1 < n_seg:
            idx = np.r_[idx, idx[-1] + 1]
        sig = timed.sigma[idx].copy()
        if i + 1 < n_seg:
            sig[-1] = 1.0
        keep = np.r_[True, np.diff(sig) > 0]
        if keep.sum() < 2:
            continue
        rates = np.gradient(s[idx][keep], sig[keep], axis=0)
        out[i] = np.nanmax(np.abs(rates), axis=0) * (1.0 + 1e-3)
    return out


def _refusal(result: CheckResult, timed: TimedPath) -> str:
    first = result.first_violation
    k = first.index
    pose = ", ".join(f"{v:.6g}" for v in timed.poses[k])
    counts = {name: int(result.violated[name].sum()) for name in result.checked if result.violated[name].any()}
    count_text = ", ".join(f"{name}: {n}" for name, n in counts.items())
    others = [str(v) for v in result.violations_at(k)][1:]
    more = ("; also at this sample: " + "; ".join(o.split(": ", 1)[1] for o in others)) if others else ""
    return (
        f"trajectory refused before any setpoint was produced: first violating sample #{k} "
        f"(t = {timed.times[k]:.6f} s, pose {pose}): {str(first).split(': ', 1)[1]}{more}. "
        f"{int((~result.ok).sum())} of {result.ok.size} samples violate a limit ({count_text})"
    )
