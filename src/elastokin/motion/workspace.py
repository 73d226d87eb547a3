"""The reachable set under the limits: 2-D slices and the maximum travel along a direction.

Reachable means *every* check of :func:`elastokin.motion.limits.check` passes: the model
solves the pose, every slider stays within its stroke and every flexure within its
allowable stress (when set).  A slice checks a whole grid as one batch; the maximum
travel (PI's ``qTRA``) scans along each direction and bisects on the checks, all
directions in one batch per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..conventions import AXIS_UNITS, POSE_AXES, axis_index
from ..errors import ConfigError
from ..platform import Platform
from ..resources import MAX_GRID_CELLS, POSE_COST, require_within
from ._model import model_name, resolve_model
from .frames import Frames
from .limits import DEFAULT_SAFETY_FACTOR, CheckResult, check

__all__ = ["Workspace", "Travel", "workspace", "max_travel", "AXES", "AXIS_UNITS"]

#: Smallest bisection tolerance of :func:`max_travel` (mm or degrees): ~1e4 ulps of a 300 mm pose.
MIN_TOLERANCE = 1e-9

#: Pose coordinate names and units (from :mod:`elastokin.conventions`).
AXES = POSE_AXES


@dataclass(frozen=True, eq=False, repr=False)
class Workspace:
    """A 2-D slice of the reachable set.

    Attributes
    ----------
    axes : tuple of 2 str
        The varied pose coordinates, e.g. ``("x", "y")``.
    values : tuple of 2 ndarray, shapes (n1,), (n2,)
        Grid values along each axis, mm or degrees.
    at : ndarray, shape (6,)
        The pose the other four coordinates are held at (user pose).
    poses : ndarray, shape (n1, n2, 6)
        Every grid pose (user poses); ``poses[i, j, axes[0]] = values[0][i]``.
    check : CheckResult
        Every limit at every grid pose (arrays shaped (n1, n2)).
    frames : Frames
    """

    axes: tuple
    values: tuple
    at: np.ndarray
    poses: np.ndarray
    check: CheckResult
    frames: Frames

    def __repr__(self) -> str:
        shape = tuple(len(v) for v in self.values)
        return f"Workspace(axes={self.axes}, shape={shape}, reachable={self.fraction:.3f}, model={self.check.model!r})"

    @property
    def feasible(self) -> np.ndarray:
        """Grid poses within every limit, shape (n1, n2)."""
        return self.check.ok

    @property
    def limiting(self) -> np.ndarray:
        """Violated constraint most beyond its limit per cell ("" where feasible), shape (n1, n2)."""
        return self.check.limiting

    @property
    def fraction(self) -> float:
        """Share of the grid that is reachable."""
        return float(self.feasible.mean())

    @cached_property
    def extent(self) -> dict:
        """Per axis, the smallest and largest grid value with a reachable cell (NaN if none)."""
        out = {}
        for k, name in enumerate(self.axes):
            rows = self.feasible.any(axis=1 - k)
            vals = self.values[k][rows]
            out[name] = (float(vals.min()), float(vals.max())) if vals.size else (math.nan, math.nan)
        return out

    def plot(self, path, title=None) -> None:
        """Save the slice with each unreachable cell coloured by its limiting constraint (matplotlib)."""
        from .plotting import plot_workspace

        plot_workspace(self, path, title=title)


def workspace(
    platform: Platform,
    *,
    axes=("x", "y"),
    ranges=((-15.0, 15.0), (-15.0, 15.0)),
    shape=(200, 200),
    at=None,
    model=None,
    frames: Frames | None = None,
    allowable: str = "yield",
    safety_factor: float = DEFAULT_SAFETY_FACTOR,
    max_cells=MAX_GRID_CELLS,
) -> Workspace:
    """Reachable set on a 2-D grid of poses, all limits checked in one batch.

    Parameters
    ----------
    platform : Platform
    axes : pair of str
        Pose coordinates to vary: ``("x", "y")`` for an x–y slice at fixed z and
        orientation, ``("rx", "ry")`` for rotation ranges at a fixed position, ...
    ranges : pair of (min, max)
        Grid limits per axis, mm or degrees.
    shape : pair of int
        Grid points per axis (default 200 × 200).
    at : array_like, shape (6,), optional
        User pose holding the other coordinates (default zeros).
    model : KinematicModel, str or None
        Default ``"nonlinear"`` if available, else ``"linear"``.
    frames : Frames, optional
        Grid poses are user poses in these frames.
    allowable, safety_factor :
        Stress limit, see :func:`elastokin.motion.limits.check`.
    max_cells : int or None
        Ceiling on ``n1 × n2``, checked before any pose is made (default
        :data:`elastokin.resources.MAX_GRID_CELLS`; 0 or None: none).

    Returns
    -------
    Workspace

    Raises
    ------
    ResourceLimitError
        The grid has more than ``max_cells`` poses.
    """
    if len(axes) != 2 or axes[0] == axes[1]:
        raise ConfigError(f"axes must be two different pose coordinates, got {axes!r}")
    idx = [axis_index(a) for a in axes]
    try:
        (a0, a1), (b0, b1) = ranges
        n1, n2 = (int(v) for v in shape)
    except (TypeError, ValueError):
        raise ConfigError(
            f"ranges must be ((min, max), (min, max)) and shape (n1, n2); got {ranges!r}, {shape!r}"
        ) from None
    if not (n1 >= 2 and n2 >= 2):
        raise ConfigError(f"shape must have at least 2 points per axis, got {shape!r}")
    if not (a1 > a0 and b1 > b0) or not all(math.isfinite(float(x)) for x in (a0, a1, b0, b1)):
        raise ConfigError(f"each range must be (min, max) of finite numbers with min < max, got {ranges!r}")
    base = np.zeros(6) if at is None else np.asarray(at, dtype=float)
    if base.shape != (6,):
        raise ConfigError(f"at must be one pose of 6 numbers (mm, degrees), got shape {base.shape}")
    frames = frames or Frames()
    bytes_each, seconds_each = POSE_COST.get(model_name(model), POSE_COST["nonlinear"])
    require_within(
        "workspace grid cells",
        n1 * n2,
        max_cells,
        keyword="max_cells",
        flag="--max-cells",
        bytes_each=bytes_each,
        seconds_each=seconds_each,
        detail=f"{n1} × {n2}",
        fix="use fewer grid points",
    )
    v1, v2 = np.linspace(a0, a1, n1), np.linspace(b0, b1, n2)
    poses = np.broadcast_to(base, (n1, n2, 6)).copy()
    poses[:, :, idx[0]] = v1[:, None]
    poses[:, :, idx[1]] = v2[None, :]
    res = check(platform, poses, model=model, frames=frames, allowable=allowable, safety_factor=safety_factor)
    return Workspace(tuple(axes), (v1, v2), base, poses, res, frames)


@dataclass(frozen=True, eq=False, repr=False)
class Travel:
    """Maximum travel from a pose along directions (PI's ``qTRA``).

    Attributes
    ----------
    start : ndarray, shape (6,)
        User pose, mm and degrees.
    directions : ndarray, shape (k, 6)
        As given (not normalised).
    distance : ndarray, shape (k,)
        Largest λ with ``start + λ · direction`` within every limit, in units of the
        direction vector (a unit axis vector: mm or degrees), to ``tolerance``.
    end : ndarray, shape (k, 6)
        ``start + distance · direction``.
    limiting : ndarray of str, shape (k,)
        The constraint violated just beyond ``end``; ``""`` when the search reached
        ``max_distance`` without a violation.
    bounded : ndarray of bool, shape (k,)
        A limit was found within ``max_distance``.
    """

    start: np.ndarray
    directions: np.ndarray
    distance: np.ndarray
    end: np.ndarray
    limiting: np.ndarray
    bounded: np.ndarray

    def __repr__(self) -> str:
        return f"Travel(distance={np.round(self.distance, 9).tolist()}, limiting={list(self.limiting)})"


#: Largest ``max_distance`` and direction component of :func:`max_travel` (mm, degrees): far beyond
#: any platform, small enough that their products stay finite.
MAX_REACH = 1e6


def max_travel(
    platform: Platform,
    start,
    directions,
    *,
    model=None,
    frames: Frames | None = None,
    max_distance: float = 50.0,
    samples: int = 50,
    tolerance: float = 1e-6,
    allowable: str = "yield",
    safety_factor: float = DEFAULT_SAFETY_FACTOR,
) -> Travel:
    """How far the platform can move from ``start`` along each direction within every limit.

    A scan of ``samples`` steps up to ``max_distance`` finds the first unreachable
    sample; bisection between it and the last reachable one then locates the limit to
    ``tolerance``.  A reachable island beyond the first unreachable sample is ignored
    (the platform could not travel to it along the line).

    Parameters
    ----------
    platform : Platform
    start : array_like, shape (6,)
        User pose, mm and degrees.
    directions : array_like, shape (6,) or (k, 6)
        Directions in pose coordinates (mm and degrees per unit λ).
    model, frames, allowable, safety_factor :
        As for :func:`workspace`.
    max_distance : float
        Search bound for λ.
    samples : int
        Scan steps before bisecting.
    tolerance : float
        Bisection stops when the bracket is narrower than this (units of λ).

    Returns
    -------
    Travel
    """
    start = np.asarray(start, dtype=float)
    if start.shape != (6,):
        raise ConfigError(f"start must be one pose of 6 numbers (mm, degrees), got shape {start.shape}")
    d = np.atleast_2d(np.asarray(directions, dtype=float))
    if d.ndim != 2 or d.shape[1] != 6 or not np.all(np.isfinite(d)):
        raise ConfigError(f"directions must have shape (6,) or (k, 6), got shape {np.shape(directions)}")
    if np.any(np.abs(d).max(axis=1) == 0):
        raise ConfigError("a direction is all zeros; give a non-zero direction (mm and degrees)")
    if not (0 < max_distance <= MAX_REACH and MIN_TOLERANCE <= tolerance < math.inf and samples >= 1):
        raise ConfigError(
            f"max_distance must be positive and at most {MAX_REACH:g}, tolerance finite and at least {MIN_TOLERANCE:g} "
            "(mm or degrees: below it a pose cannot resolve the step), and samples >= 1"
        )
    if not np.abs(d).max() <= MAX_REACH:
        raise ConfigError(
            f"a direction has a component over {MAX_REACH:g}; give a unit-sized direction (mm and degrees)"
        )
    frames = frames or Frames()
    kw = dict(model=resolve_model(platform, model), frames=frames, allowable=allowable, safety_factor=safety_factor)
    k = d.shape[0]

    lam = np.linspace(0.0, max_distance, samples + 1)
    scan = check(platform, start + lam[None, :, None] * d[:, None, :], **kw)
    ok = scan.ok  # (k, samples + 1)
    bounded = ~ok.all(axis=1)
    first_bad = np.where(bounded, np.argmax(~ok, axis=1), samples)
    limiting = np.array([scan.limiting[i, first_bad[i]] if bounded[i] else "" for i in range(k)], dtype=object)
    at_start = first_bad == 0
    lo = np.where(bounded, lam[np.maximum(first_bad - 1, 0)], max_distance)
    hi = np.where(bounded, lam[first_bad], max_distance)
    lo = np.where(at_start, 0.0, lo)
    hi = np.where(at_start, 0.0, hi)
    active = bounded & ~at_start
    steps = max(0, math.ceil(math.log2((max_distance / samples) / tolerance))) if active.any() else 0
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        res = check(platform, start + mid[:, None] * d, **kw)
        good = res.ok
        lo = np.where(active & good, mid, lo)
        hi = np.where(active & ~good, mid, hi)
        limiting = np.where(active & ~good, res.limiting, limiting)
    return Travel(start, d, lo, start + lo[:, None] * d, limiting, bounded)
