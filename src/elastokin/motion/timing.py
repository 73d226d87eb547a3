"""Timing: a path sampled on the servo grid, rest to rest on trapezoidal profiles.

:func:`time_parametrize`: every segment runs rest to rest on a **trapezoidal** profile of σ
(constant acceleration, cruise, constant deceleration; not jerk-limited), slow enough that
every axis keeps its velocity and acceleration limit, ``|q_i′ σ̇| ≤ v_i`` and
``|q_i′ σ̈ + q_i″ σ̇²| ≤ a_i`` (bounded with the maxima of ``|q′|`` and ``|q″|`` along the
segment; half the acceleration budget is reserved for the curvature term), and, given the
slider rates ``|ds/dσ|``, every slider its speed limit.  Each segment's duration is rounded
*up* to a whole number of servo periods (which only slows it), so samples fall on the servo
grid ``t_k = k / rate`` and every segment ends exactly on its end point.  Per-axis limits
apply to the commanded (user-frame) coordinates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..resources import MAX_SAMPLES, POSE_COST, require_samples, require_within
from ._validate import LARGEST_RATE
from ._validate import positive as _positive
from .limits import MotionLimits
from .paths import Path

__all__ = ["TimedPath", "time_parametrize", "DEFAULT_RATE", "CURVATURE_SHARE"]

#: Servo rate, Hz.
DEFAULT_RATE = 1000.0
#: Share of the acceleration budget the curvature term may use at cruise speed.
CURVATURE_SHARE = 0.5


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
        if v >= math.sqrt(a):  # v²/a >= 1 (without overflow): triangular, never reaches v
            ta = math.sqrt(1.0 / a)
            v, T = a * ta, 2.0 * ta
        else:
            ta = v / a
            T = 1.0 / v + v / a
        periods = T * stretch * rate
        if not periods < 2.0**62:  # limits and rate that no sample count can meet
            raise ConfigError(
                f"a path segment would take {periods:.3g} servo periods at {rate:g} Hz; raise the speed and "
                "acceleration limits or shorten the path"
            )
        steps = max(1, math.ceil(periods - 1e-9))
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
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # a subnormal d1 overflows: refused below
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


def time_parametrize(
    path: Path,
    limits: MotionLimits | None = None,
    rate: float = DEFAULT_RATE,
    *,
    actuator_rates=None,
    max_samples=MAX_SAMPLES,
    _sample_cost=POSE_COST["linear"],
) -> TimedPath:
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
    max_samples : int or None
        Ceiling on the samples (and on the points the path's derivatives are bounded on),
        checked before anything is sampled (default :data:`elastokin.resources.MAX_SAMPLES`;
        0 or None: none).

    Returns
    -------
    TimedPath
        Every sample within the velocity and acceleration limits.

    Raises
    ------
    ResourceLimitError
        The trajectory would need more than ``max_samples`` samples.
    """
    limits = limits or MotionLimits()
    rate = _positive(rate, "servo rate (Hz)", smallest=1e-3, largest=LARGEST_RATE)
    if actuator_rates is not None:
        actuator_rates = np.asarray(actuator_rates, dtype=float)
        if actuator_rates.shape != (len(path.segments), 6):
            raise ConfigError(f"actuator_rates must have shape ({len(path.segments)}, 6), got {actuator_rates.shape}")
    vel, acc = np.array(limits.velocity), np.array(limits.acceleration)
    require_samples(  # every segment takes at least one sample besides the first
        len(path.segments) + 1,
        max_samples,
        cost=_sample_cost,
        detail=f"at least one a segment, {len(path.segments)} segments",
        fix="use fewer segments (waypoints, raster lines)",
    )
    require_within(  # the derivative-bound grid (3 points a line, ≤ 2049 an arc, 2048 a spiral turn)
        "path evaluation points",
        sum(seg._grid() for seg in path.segments),
        3 * max(int(max_samples), MAX_SAMPLES) if max_samples else None,
        keyword="max_samples",
        flag="--max-samples",
        bytes_each=150,
        seconds_each=1e-6,
        detail=f"{len(path.segments)} segments, 2048 points a spiral turn",
        fix="use fewer turns",
    )
    profiles = []
    for i, seg in enumerate(path.segments):
        v, a = _rate_bounds(seg, limits, None if actuator_rates is None else actuator_rates[i])
        profiles.append(_Profile.build(v, a, rate))
    n_samples = 1 + sum(prof.steps for prof in profiles)
    require_samples(
        n_samples,
        max_samples,
        cost=_sample_cost,
        detail=f"{rate:g} Hz × {(n_samples - 1) / rate:.4g} s",
        fix="lower --rate, shorten the path or raise the speed limits",
    )
    chunks = []
    offset = 0
    durations = []
    for i, seg in enumerate(path.segments):
        prof = profiles[i]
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
        path=path,
        limits=limits,
        times=cat["k"] / rate,
        poses=cat["q"],
        velocities=cat["qd"],
        accelerations=cat["qdd"],
        segment=cat["seg"],
        sigma=cat["sig"],
        durations=np.array(durations),
        rate=rate,
    )
