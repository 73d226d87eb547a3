"""Alignment routines: first light, area scan, gradient search, angular alignment.

Every routine drives a *bench* — anything with the methods of :class:`Bench` — in the
command frame of the machine (tool frame, pivot at the fibre tip): poses ``(x, y, z, rx,
ry, rz)`` in mm and degrees, z along the optical axis, so x and y are the lateral plane
and rx, ry tilt the fibre about its tip.  Each returns an :class:`AlignmentResult`.

The routines follow the commercial ones they are named after: Aerotech's spiral
first-light search, PI's area scan with a Gaussian-fit / centroid peak estimate and its
gradient search by circular dither.  They assume nothing of the bench beyond the
protocol, so the same code drives the simulated bench and a real one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..errors import ConfigError

__all__ = [
    "Bench",
    "AlignmentResult",
    "spiral_search",
    "area_scan",
    "gradient_search",
    "angular_alignment",
    "spiral_path",
    "raster_path",
]


class Bench(Protocol):
    """What a routine needs of the machine and its power meter.

    * ``pose()`` — the commanded pose, shape (6,), mm and degrees (command frame).
    * ``move_to(pose)`` — a point-to-point move; returns when the axes are on target.
    * ``scan(path, rate)`` — stream ``path`` (shape (k, 6)) as setpoints at ``rate`` Hz and
      return ``(positions, powers)``: the pose read back (shape (k, 6), mm and degrees) and
      the power (shape (k,), W) recorded together at each servo period — fits use where
      the machine *was* when a power was read, not where it was told to be.
    * ``power(samples=1)`` — mean of ``samples`` readings at the current position, W.
    * ``now()`` — seconds on the bench's clock (simulated or wall).
    * ``moves``, ``samples`` — running counts of point-to-point moves and power readings.
    """

    moves: int
    samples: int

    def pose(self) -> np.ndarray: ...

    def move_to(self, pose) -> None: ...

    def scan(self, path, rate: float) -> tuple[np.ndarray, np.ndarray]: ...

    def power(self, samples: int = 1) -> float: ...

    def now(self) -> float: ...


@dataclass(frozen=True)
class AlignmentResult:
    """What a routine did and where it left the machine.

    Attributes
    ----------
    routine : str
    found : bool
        The routine reached its goal (first light over threshold; a peak inside the scan;
        the gradient search converged).
    peak_power : float
        Largest power read, W.
    final_pose : ndarray, shape (6,)
        Commanded pose at the end (the estimated optimum), mm and degrees.
    final_power : float
        Power read at ``final_pose``, W.
    elapsed_s : float
        Bench-clock time the routine took, s.
    moves, samples : int
        Point-to-point moves and power readings it made.
    path : ndarray, shape (k, 6)
        Where each power was read (read-back poses of scans; targets of moves), in order.
    powers : ndarray, shape (k,)
        Power read at each, W (NaN where none was read).
    detail : dict
        Routine-specific data (scan grid, fit, iterations).
    """

    routine: str
    found: bool
    peak_power: float
    final_pose: np.ndarray
    final_power: float
    elapsed_s: float
    moves: int
    samples: int
    path: np.ndarray
    powers: np.ndarray
    detail: dict = field(default_factory=dict)


class _Record:
    """Counts and path of one routine on a bench (the bench's counters are cumulative)."""

    def __init__(self, bench: Bench, routine: str):
        self.bench, self.routine = bench, routine
        self.t0, self.moves0, self.samples0 = bench.now(), bench.moves, bench.samples
        self.path: list[np.ndarray] = []
        self.powers: list[np.ndarray] = []

    def scan(self, path, rate) -> tuple[np.ndarray, np.ndarray]:
        x, p = self.bench.scan(path, rate)
        self.path.append(np.asarray(x, dtype=float))
        self.powers.append(np.asarray(p, dtype=float))
        return np.asarray(x, dtype=float), np.asarray(p, dtype=float)

    def move(self, pose, read: int = 0) -> float:
        self.bench.move_to(pose)
        p = self.bench.power(read) if read else math.nan
        self.path.append(np.asarray(pose, dtype=float)[None])
        self.powers.append(np.array([p]))
        return p

    def absorb(self, sub: "AlignmentResult") -> None:
        """Take a nested routine's path and readings into this one's."""
        self.path.append(sub.path)
        self.powers.append(sub.powers)

    def result(self, found, final_pose, final_power, **detail) -> AlignmentResult:
        path = np.concatenate(self.path) if self.path else np.empty((0, 6))
        powers = np.concatenate(self.powers) if self.powers else np.empty(0)
        peak = float(np.nanmax(powers)) if np.isfinite(powers).any() else math.nan
        return AlignmentResult(
            routine=self.routine,
            found=bool(found),
            peak_power=peak,
            final_pose=np.asarray(final_pose, dtype=float),
            final_power=float(final_power),
            elapsed_s=self.bench.now() - self.t0,
            moves=self.bench.moves - self.moves0,
            samples=self.bench.samples - self.samples0,
            path=path,
            powers=powers,
            detail=detail,
        )


# -------------------------------------------------------------------------------------------
# Paths (lateral plane of the command frame)
# -------------------------------------------------------------------------------------------
def spiral_path(center, pitch, max_radius, speed, rate) -> np.ndarray:
    """Archimedean spiral ``r = pitch · φ / 2π`` from ``center`` at constant path speed.

    Parameters
    ----------
    center : array_like, shape (6,)
        mm, degrees.
    pitch, max_radius : float
        Distance between turns and the largest radius, mm.
    speed : float
        Path speed, mm/s.
    rate : float
        Setpoints per second, Hz.

    Returns
    -------
    ndarray, shape (k, 6)
    """
    _positive(pitch=pitch, max_radius=max_radius, speed=speed, rate=rate)
    # arc length s(φ) ≈ pitch φ² / 4π (exact for r ≫ pitch), hence φ(s) = √(4π s / pitch)
    length = math.pi * max_radius**2 / pitch
    s = np.arange(0.0, length, speed / rate)
    phi = np.sqrt(4.0 * math.pi * s / pitch)
    r = pitch * phi / (2.0 * math.pi)
    path = np.repeat(np.asarray(center, dtype=float)[None], s.size, axis=0)
    path[:, 0] += r * np.cos(phi)
    path[:, 1] += r * np.sin(phi)
    return path


def raster_path(center, width, height, line_spacing, speed, rate) -> np.ndarray:
    """Serpentine raster over a ``width × height`` rectangle centred on ``center``.

    Lines run along x, alternate in direction, and are ``line_spacing`` apart in y; the
    alternation cancels, in the fitted centre, the lag of power behind position.

    Returns
    -------
    ndarray, shape (k, 6) — mm, degrees.
    """
    _positive(width=width, height=height, line_spacing=line_spacing, speed=speed, rate=rate)
    n_lines = int(round(height / line_spacing)) + 1
    n_points = max(int(round(width / (speed / rate))) + 1, 2)
    x = np.linspace(-width / 2, width / 2, n_points)
    rows = []
    for k, y in enumerate(np.linspace(-height / 2, height / 2, n_lines)):
        xs = x if k % 2 == 0 else x[::-1]
        row = np.repeat(np.asarray(center, dtype=float)[None], n_points, axis=0)
        row[:, 0] += xs
        row[:, 1] += y
        rows.append(row)
    return np.concatenate(rows)


# -------------------------------------------------------------------------------------------
# Routines
# -------------------------------------------------------------------------------------------
def spiral_search(
    bench: Bench,
    *,
    threshold: float,
    pitch: float = 0.008,
    max_radius: float = 0.1,
    speed: float = 2.0,
    rate: float = 1000.0,
    turns_per_scan: int = 1,
) -> AlignmentResult:
    """First light: an Archimedean spiral in the lateral plane until the power crosses ``threshold``.

    The spiral is streamed ``turns_per_scan`` turns at a time; after the first reading over
    ``threshold`` the search stops and moves to the best point seen.

    Parameters
    ----------
    threshold : float
        Power that counts as light, W.
    pitch : float
        Distance between turns, mm: below twice the radius at which the coupled power falls
        to ``threshold`` (≈ 9 µm for SMF-28 on a 3 µm coupler at −30 dB), so no spot is missed.
    max_radius : float
        Give up beyond this, mm.
    speed, rate : float
        Path speed (mm/s) and setpoints per second (Hz).
    """
    rec = _Record(bench, "spiral_search")
    start = bench.pose().copy()
    path = spiral_path(start, pitch, max_radius, speed, rate)
    per_turn_radius = pitch * turns_per_scan
    radius = np.hypot(path[:, 0] - start[0], path[:, 1] - start[1])
    edges = np.searchsorted(radius, np.arange(per_turn_radius, max_radius + per_turn_radius, per_turn_radius))
    best_pose, best_power, begin = start, -math.inf, 0
    for end in np.unique(np.append(edges, radius.size)):
        if end <= begin:
            continue
        x, p = rec.scan(path[begin:end], rate)
        k = int(np.argmax(p))
        if p[k] > best_power:
            best_pose, best_power = _with_lateral(start, x[k]), float(p[k])
        if best_power >= threshold:
            break
        begin = end
    found = best_power >= threshold
    final = best_pose if found else start
    final_power = rec.move(final, read=1)
    return rec.result(found, final, final_power, threshold=threshold)


def area_scan(
    bench: Bench,
    *,
    width: float = 0.03,
    height: float | None = None,
    line_spacing: float = 0.0015,
    pattern: str = "raster",
    estimator: str = "gaussian",
    speed: float = 2.0,
    rate: float = 1000.0,
    fit_fraction: float = 0.2,
    rescans: int = 1,
) -> AlignmentResult:
    """Scan an area around the current pose and move to the estimated peak.

    Parameters
    ----------
    width, height : float
        Size of the scanned area, mm (``height`` defaults to ``width``; for a spiral,
        ``width`` is the diameter).
    line_spacing : float
        Distance between raster lines (or spiral turns), mm.
    pattern : {"raster", "spiral"}
    estimator : {"gaussian", "centroid", "max"}
        ``"gaussian"``: least-squares fit of a 2-D quadratic to log-power over the samples
        above ``fit_fraction`` of the maximum (a Gaussian mode's coupling is exactly
        Gaussian in offset); ``"centroid"``: power-weighted centroid of those samples;
        ``"max"``: the best sample.
    rescans : int
        When the estimate falls outside the scanned area (the peak lay beyond its edge), scan
        again around the best sample, up to this many times.
    """
    if pattern not in ("raster", "spiral"):
        raise ConfigError(f"pattern must be 'raster' or 'spiral', got {pattern!r}")
    if estimator not in ("gaussian", "centroid", "max"):
        raise ConfigError(f"estimator must be 'gaussian', 'centroid' or 'max', got {estimator!r}")
    height = width if height is None else height
    rec = _Record(bench, "area_scan")
    for attempt in range(rescans + 1):
        center = bench.pose().copy()
        if pattern == "raster":
            path = raster_path(center, width, height, line_spacing, speed, rate)
        else:
            path = spiral_path(center, line_spacing, width / 2, speed, rate)
        x, p = rec.scan(path, rate)
        xy = x[:, :2]
        k = int(np.argmax(p))
        use = p >= fit_fraction * p[k]
        if estimator == "max":
            peak = xy[k]
        elif estimator == "centroid":
            w = p[use]
            peak = (xy[use] * w[:, None]).sum(axis=0) / w.sum()
        else:
            peak = _gaussian_peak(xy[use], p[use], fallback=xy[k])
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        inside = bool(np.all(peak >= lo) and np.all(peak <= hi))
        final = center.copy()
        final[:2] = peak if inside else xy[k]
        final_power = rec.move(final, read=1)
        if inside:
            break
    return rec.result(
        inside, final, final_power, estimator=estimator, pattern=pattern, scan_xy=xy, scan_power=p, attempts=attempt + 1
    )


def gradient_search(
    bench: Bench,
    *,
    radius: float = 0.002,
    frequency: float = 10.0,
    rate: float = 1000.0,
    tolerance: float = 5e-6,
    max_iterations: int = 20,
    max_step: float | None = None,
    track_s: float = 0.0,
) -> AlignmentResult:
    """Hill climb by circular dither in the lateral plane.

    Each iteration streams one circle of ``radius`` about the current point at ``frequency``
    and reads the power at its centre.  For a Gaussian peak, ``log P = K − |x − x₀|²/ρ²``:
    a least-squares fit of ``K + g·(x − c) + h |x − c|²`` to log-power at the read-back
    positions (the circle's mean lies ``r²/ρ²`` below the centre, its first harmonic is
    ``2 r (x₀ − c)/ρ²``) gives the Newton step ``x₀ − c = −g / 2h``, exact for a Gaussian
    and clipped to ``max_step`` (default 3 × radius) for anything else.

    Parameters
    ----------
    radius : float
        Dither radius, mm (PI: 2–4 µm).
    frequency : float
        Dither revolutions per second, Hz.
    tolerance : float
        Stop when a step is shorter than this, mm.
    track_s : float
        After convergence, keep dithering for this long (s) to track a drifting peak.
    """
    _positive(radius=radius, frequency=frequency, rate=rate, tolerance=tolerance)
    max_step = 3.0 * radius if max_step is None else max_step
    rec = _Record(bench, "gradient_search")
    center = bench.pose().copy()
    n = max(int(round(rate / frequency)), 8)
    phi = 2.0 * math.pi * np.arange(1, n + 1) / n  # ends where it starts: back at the centre's radius
    ring = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    converged, iterations, steps = False, 0, []
    t_track_end = None
    while iterations < max_iterations or t_track_end is not None:
        iterations += 1
        circle = np.repeat(center[None], n, axis=0)
        circle[:, :2] += radius * ring
        x, p_ring = rec.scan(circle, rate)
        p_center = rec.move(center, read=max(n // 8, 1))
        if p_center <= 0 or np.any(p_ring <= 0):
            break  # no light to climb on: first light or an area scan has to come first
        step = _newton_step(
            np.vstack([x[:, :2] - center[:2], np.zeros(2)]), np.log(np.append(p_ring, p_center)), radius
        )
        length = float(np.linalg.norm(step))
        if length > max_step:
            step *= max_step / length
        center = center.copy()
        center[:2] += step
        steps.append(length)
        if length < tolerance and not converged:
            converged = True
            if track_s <= 0:
                break
            t_track_end = bench.now() + track_s
        if t_track_end is not None and bench.now() >= t_track_end:
            break
    final_power = rec.move(center, read=max(n // 8, 1))
    return rec.result(converged, center, final_power, iterations=iterations, steps_mm=np.array(steps))


def angular_alignment(
    bench: Bench, *, span: float = 0.6, points: int = 3, axes=("rx", "ry"), recentre: dict | None = None
) -> AlignmentResult:
    """Tilt about the pivot (the fibre tip), re-centring laterally at each angle.

    For each tilt axis, ``points`` angles over ``±span`` degrees about the current one are
    visited; at each a gradient search re-centres the fibre laterally and its final power
    is recorded; a parabola fitted to log-power over angle gives the best angle, where a
    last gradient search ends.

    Parameters
    ----------
    span : float
        Half-range of the tilt scan, degrees.
    points : int
        Angles per axis (≥ 3, odd keeps the current angle among them).
    axes : sequence of {"rx", "ry"}
    recentre : dict, optional
        Keyword arguments of :func:`gradient_search` for the re-centring.
    """
    if points < 3:
        raise ConfigError(f"angular_alignment needs at least 3 angles per axis, got {points}")
    index = {"rx": 3, "ry": 4}
    for a in axes:
        if a not in index:
            raise ConfigError(f"tilt axes must be 'rx' or 'ry', got {a!r}")
    opts = dict(frequency=25.0, tolerance=2e-5, max_iterations=3) | (recentre or {})
    rec = _Record(bench, "angular_alignment")
    pose = bench.pose().copy()
    fits = {}
    for a in axes:
        j = index[a]
        angles = pose[j] + np.linspace(-span, span, points)
        best = []
        for angle in angles:
            target = pose.copy()
            target[j] = angle
            rec.move(target)
            g = gradient_search(bench, **opts)
            rec.absorb(g)
            best.append((g.final_pose, g.final_power))
        log_p = np.log([max(p, 1e-300) for _, p in best])
        c2, c1, _ = np.polyfit(angles - pose[j], log_p, 2)
        if c2 < 0:
            optimum = pose[j] - c1 / (2.0 * c2)
            optimum = float(np.clip(optimum, angles[0], angles[-1]))
        else:
            optimum = float(angles[int(np.argmax(log_p))])
        k = int(np.argmin(abs(angles - optimum)))
        pose = best[k][0].copy()
        pose[j] = optimum
        fits[a] = dict(angles_deg=angles, log_power=log_p, optimum_deg=optimum)
    rec.move(pose)
    g = gradient_search(bench, **opts)
    rec.absorb(g)
    return rec.result(g.found, g.final_pose, g.final_power, fits=fits)


def _newton_step(dxy, log_p, radius) -> np.ndarray:
    """Step to the peak of ``log p ≈ K + g·dx + h |dx|²`` fitted by least squares (mm)."""
    A = np.column_stack([np.ones(len(log_p)), dxy, (dxy**2).sum(axis=1)])
    (_, gx, gy, h), *_ = np.linalg.lstsq(A, log_p, rcond=None)
    g = np.array([gx, gy])
    if h < 0:
        return -g / (2.0 * h)
    norm = float(np.linalg.norm(g))  # past the curvature (between peaks, or noise): climb
    return g / norm * radius if norm > 0 else np.zeros(2)


def _with_lateral(pose, read_back) -> np.ndarray:
    """``pose`` with its lateral coordinates (x, y) taken from a read-back pose."""
    out = np.asarray(pose, dtype=float).copy()
    out[:2] = read_back[:2]
    return out


def _gaussian_peak(xy, p, fallback) -> np.ndarray:
    """Peak of the quadratic ``log p = c0 + c1 x + c2 y + c3 x² + c4 x y + c5 y²`` (least squares)."""
    if len(p) < 6:
        return np.asarray(fallback, dtype=float)
    ref = xy.mean(axis=0)
    x, y = (xy - ref).T
    A = np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=1)
    c, *_ = np.linalg.lstsq(A, np.log(p), rcond=None)
    H = np.array([[2 * c[3], c[4]], [c[4], 2 * c[5]]])
    if np.linalg.det(H) <= 0 or H[0, 0] >= 0:  # not a maximum: fall back to the best sample
        return np.asarray(fallback, dtype=float)
    return ref + np.linalg.solve(H, -c[1:3])


def _positive(**values) -> None:
    for name, v in values.items():
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ConfigError(f"{name} must be a positive number, got {v!r}")
