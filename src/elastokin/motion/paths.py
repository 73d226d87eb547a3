"""Paths: pure geometry in user-pose coordinates (mm, degrees; see :mod:`elastokin.motion.frames`).

A :class:`Path` is a sequence of segments, each a curve ``q(σ)``, ``σ ∈ [0, 1]``: :func:`line`,
:func:`circle` / :func:`arc`, :func:`spiral`, :func:`raster`, :func:`waypoints`.  Straight lines
are straight in all six pose coordinates (rotation angles interpolated linearly).  Timing is
:mod:`elastokin.motion.timing`'s job, setpoints :mod:`elastokin.motion.planning`'s.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..conventions import POSE_AXES
from ..errors import ConfigError
from ..resources import MAX_SAMPLES, require_within
from ._validate import positive as _positive
from ._validate import vector as _vec

__all__ = [
    "Line",
    "Arc",
    "Spiral",
    "Path",
    "line",
    "circle",
    "arc",
    "spiral",
    "raster",
    "waypoints",
    "plane_axes",
]

#: Points per turn (arcs, spirals) used to bound |q′| and |q″| along a segment.
_GRID_PER_TURN = 2048
#: Path continuity tolerance between segments, mm or degrees.
_JOIN_TOLERANCE = 1e-9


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

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-axis lower and upper bound of ``q`` along the segment, shape (6,) each (no sampling)."""
        raise NotImplementedError

    def _sigma_span(self) -> float:
        """Where the derivative bounds are sampled: σ ∈ [0, span] (< 1 for periodic curves)."""
        return 1.0

    def derivative_bounds(self):
        """Per-axis ``max |dq/dσ|`` and ``max |d²q/dσ²|`` along the segment, each shape (6,)."""
        sigma = np.linspace(0.0, self._sigma_span(), self._grid())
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

    def extent(self):
        a, b = np.array(self.p0), np.array(self.p1)
        return np.minimum(a, b), np.maximum(a, b)

    def evaluate(self, sigma):
        s = np.asarray(sigma, dtype=float)[:, None]
        a, b = np.array(self.p0), np.array(self.p1)
        d = b - a
        q = a + s * d
        q = np.where(s == 1.0, b, q)  # land on the end point exactly
        return q, np.broadcast_to(d, q.shape).copy(), np.zeros_like(q)


#: Largest arc sweep, degrees (10⁹ turns): far beyond what the sample ceiling lets any trajectory
#: run, and small enough that the path's derivatives (∝ sweep²) cannot overflow.
MAX_SWEEP = 360.0e9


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
        if not (math.isfinite(self.sweep) and 1e-9 <= abs(self.sweep) <= MAX_SWEEP):
            raise ConfigError(
                f"arc sweep must be an angle of 1e-9 to {MAX_SWEEP:g} degrees (10⁹ turns) either way, got {self.sweep!r}"
            )

    def _grid(self):
        return max(65, int(_GRID_PER_TURN * min(abs(self.sweep), 360.0) / 360.0) + 1)

    def _sigma_span(self):
        # the derivatives repeat every turn: one turn bounds them for any sweep
        return min(1.0, 360.0 / abs(self.sweep))

    def extent(self):
        c = np.array(self.center)
        half = self.radius * np.hypot(self.u, self.v)
        return c - half, c + half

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

    def extent(self):
        c = np.array(self.center)
        half = (self.start_radius + self.pitch * self.turns) * np.hypot(self.u, self.v)
        return c - half, c + half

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
        return (c + r * radial, q_p * phi_s[:, None], q_pp * phi_s[:, None] ** 2 + q_p * phi_ss[:, None])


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

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-axis bounds of every pose of the path, shape (6,) each, mm/deg (analytic, no sampling)."""
        lows, highs = zip(*(s.extent() for s in self.segments))
        return np.min(lows, axis=0), np.max(highs, axis=0)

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
        if (
            len(names) != 2
            or "".join(names) != plane.replace(" ", "").replace(",", "").replace("-", "").lower()
            or names[0] == names[1]
            or names[0].startswith("r") != names[1].startswith("r")
        ):
            raise ConfigError(
                f"plane {plane!r} must name two different axes of one kind, e.g. 'xy', 'xz', 'yz' "
                "or 'rxry'; or give two vectors spanning it"
            )
        u, v = np.zeros(6), np.zeros(6)
        u[POSE_AXES.index(names[0])] = 1.0
        v[POSE_AXES.index(names[1])] = 1.0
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
    return Path(
        (Arc(_center(center), radius, u, v, start_angle, sweep),), name="circle" if abs(sweep) == 360.0 else "arc"
    )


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


def raster(width, height, spacing, *, plane="xy", center=None, max_samples=MAX_SAMPLES) -> Path:
    """A serpentine (boustrophedon) area scan, stopping at each corner.

    Lines of length ``width`` along the plane's first axis, ``spacing`` apart along the
    second, covering ``height`` (rounded down to whole lines), centred on ``center``;
    starts at the (−, −) corner.

    Parameters
    ----------
    width, height, spacing : float
        mm (or degrees).
    plane, center : see :func:`circle`
    max_samples : int or None
        Ceiling on the segments (each takes at least one servo sample; see
        :mod:`elastokin.resources`); checked before any point is made.
    """
    width = _positive(width, "raster width")
    height = float(height)
    spacing = _positive(spacing, "raster line spacing")
    if not (math.isfinite(height) and height >= 0):
        raise ConfigError(f"raster height must be >= 0, got {height!r}")
    lines = math.floor(height / spacing + 1e-9) + 1
    require_within(
        "raster segments",
        2 * lines - 1,
        max_samples,
        keyword="max_samples",
        flag="--max-samples",
        bytes_each=600,
        detail=f"height {height:g} / spacing {spacing:g}, two segments a line",
        fix="use a larger --spacing or a smaller --height",
    )
    u, v = plane_axes(plane)
    c = np.array(_center(center))
    n_lines = int(lines)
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
