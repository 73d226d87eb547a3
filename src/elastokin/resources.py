"""Resource ceilings: every size a user controls has a documented default and an override.

A request over a ceiling is refused *before* anything is allocated or sampled, with a
:class:`ResourceLimitError` (a :class:`~elastokin.errors.ConfigError`, CLI exit code 2) whose
one sentence names the size, the ceiling, an estimate of the memory and time the request
would need, and the override: a keyword argument of the API (``max_samples=N``) and the
matching CLI flag (``--max-samples N``).  The scheme is the same for every resource:

========================  =============================  ================  =================
resource                  default ceiling                API keyword       CLI flag
========================  =============================  ================  =================
trajectory samples        :data:`MAX_SAMPLES`            ``max_samples``   ``--max-samples``
workspace grid cells      :data:`MAX_GRID_CELLS`         ``max_cells``     ``--max-cells``
sweep evaluations         :data:`MAX_SWEEP_EVALUATIONS`  ``max_cells``     ``--max-cells``
design grid cells         :data:`MAX_DESIGN_CELLS`       ``max_cells``     ``--max-cells``
rows of an input file     :data:`MAX_INPUT_ROWS`         ``max_rows``      ``--max-rows``
calibration plan poses    :data:`MAX_PLAN_POSES`         ``max_poses``     ``--max-poses``
FEA mesh elements         :data:`MAX_MESH_ELEMENTS`      ``max_elements``  (API only)
GCS command line (bytes)  :data:`MAX_GCS_LINE`           ``max_line``      ``--max-line``
local sweep workers       :data:`MAX_WORKERS`            ``max_workers``   ``--max-workers``
========================  =============================  ================  =================

Passing ``0`` (or ``None`` in the API) as the override lifts a ceiling entirely.  Geometric
plausibility is checked before any sampling too: :func:`pose_bound` is a bound on the pose
coordinates any pose of a platform can have (a circle of 1e9 mm is refused as beyond the
workspace without building it).

The estimates use the per-item costs below, measured on the development machine (2 cores,
shared; upper bounds under load): they tell an order of magnitude, not a promise.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ConfigError

__all__ = [
    "ResourceLimitError",
    "MAX_SAMPLES",
    "MAX_GRID_CELLS",
    "MAX_SWEEP_EVALUATIONS",
    "MAX_DESIGN_CELLS",
    "MAX_INPUT_ROWS",
    "MAX_PLAN_POSES",
    "MAX_INPUT_BYTES_PER_ROW",
    "MAX_MESH_ELEMENTS",
    "MAX_GCS_LINE",
    "MAX_WORKERS",
    "MAX_ROTATION",
    "POSE_COST",
    "require_within",
    "require_samples",
    "check_input_file",
    "pose_bound",
    "check_plausible",
    "human_bytes",
    "human_seconds",
]

#: Samples of one trajectory (rate × duration): 10⁶ is 16.7 min at the default 1 kHz servo rate.
#: Also bounds a path's segments (each takes at least one sample; a raster's lines), and three
#: times the larger of it and ``max_samples`` bounds the points a path is evaluated on to bound
#: its derivatives (3 a line, ≤ 2049 an arc, 2048 a spiral turn).
MAX_SAMPLES = 1_000_000
#: Poses of a workspace slice (N₁ × N₂): 10⁶ is a 1000 × 1000 grid (the default is 200 × 200).
MAX_GRID_CELLS = 1_000_000
#: Forward solves of a tolerance sweep (samples × poses).
MAX_SWEEP_EVALUATIONS = 10_000_000
#: Designs of a design sweep (the product of the ``--grid`` counts).
MAX_DESIGN_CELLS = 100_000
#: Poses of a calibration plan (each draws 8 candidates and a Jacobian row block of ≈ 3 kB).
MAX_PLAN_POSES = 5_000
#: Data rows of one input file (CSV poses, actuators, measurements, workspace files).
MAX_INPUT_ROWS = 1_000_000
#: A file larger than ``MAX_INPUT_BYTES_PER_ROW × max_rows`` bytes is refused before it is read.
MAX_INPUT_BYTES_PER_ROW = 1024
#: Elements of one FEA mesh (the default mesh has ≈ 430; 20 000 is ≈ 45× refined).
MAX_MESH_ELEMENTS = 20_000
#: Bytes of one GCS command line; a longer line is dropped and latches GCS error 3, the
#: connection stays open (:data:`elastokin.device.gcs.MAX_LINE`, the same number).
MAX_GCS_LINE = 4096
#: Worker processes of a sweep's local Dask cluster (``--workers``): each is a Python process
#: with elastokin, numba and its kernels loaded, ≈ 200 MB resident and seconds to start
#: (:data:`WORKER_COST`); 64 is 12.8 GB.  The default (one per core) is not checked.
MAX_WORKERS = 64
#: Rough cost of one local worker process: (bytes, seconds) — peak RSS of a process that imported
#: elastokin.sweep and dask.distributed and solved one nonlinear forward pose (199 MB measured),
#: and its start-up and kernel load (cached kernels; under load, an upper bound).
WORKER_COST = (200e6, 3.0)
#: Largest magnitude of a rotation coordinate of a pose, degrees (beyond, fixed-axis angles
#: repeat themselves; no compliant platform turns this far).
MAX_ROTATION = 180.0

#: Rough cost of one pose through a model and every limit check: (bytes, seconds) per pose.
#: Peak traced memory and wall time per pose of a 100 × 100 ``workspace`` slice (hou-6pss, 2 shared
#: cores at load ≈ 9: upper bounds), rounded up to leave room for a trajectory's own arrays and
#: its CSV text; "fea": one CalculiX large-deflection pose (docs/fea.md, ≈ 3 to 6 s).
POSE_COST = {
    "rigid": (1_000, 1e-5),
    "linear": (1_500, 3e-5),
    "nonlinear": (2_000, 5e-4),
    "fea": (50_000, 3.0),
}


class ResourceLimitError(ConfigError):
    """A request over a resource ceiling (exit code 2): nothing was allocated or written.

    Attributes
    ----------
    what : str
        The size that is too large, e.g. ``"trajectory samples"``.
    requested, limit : float
        The size asked for and the ceiling.
    override : str
        How to raise the ceiling (API keyword and CLI flag).
    """

    def __init__(self, message, *, what="", requested=math.nan, limit=math.nan, override=""):
        super().__init__(message)
        self.what = what
        self.requested = requested
        self.limit = limit
        self.override = override


def human_bytes(n: float) -> str:
    """``n`` bytes as a short text (kB = 1000 B ... PB)."""
    if not math.isfinite(n):
        return "unbounded memory"
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if abs(n) < 1000:
            return f"{n:.3g} {unit}"
        n /= 1000.0
    return f"{n:.3g} PB"


def human_seconds(t: float) -> str:
    """``t`` seconds as a short text (s, min, h, days, years)."""
    if not math.isfinite(t):
        return "unbounded time"
    for unit, size in (("years", 3.156e7), ("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if t >= size:
            return f"{t / size:.3g} {unit}"
    return f"{t:.3g} s"


def _limit(limit):
    """A ceiling as given: None or 0 = no ceiling; otherwise a positive integer."""
    if limit is None:
        return None
    try:
        value = int(limit)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(f"a resource ceiling must be a non-negative integer (0: none), got {limit!r}") from None
    if value < 0 or value != limit:
        raise ConfigError(f"a resource ceiling must be a non-negative integer (0: none), got {limit!r}")
    return value or None


def require_within(
    what: str,
    requested: float,
    limit,
    *,
    keyword: str,
    flag: str | None,
    bytes_each: float = 0.0,
    seconds_each: float = 0.0,
    detail: str = "",
    fix: str = "",
    at_least: bool = False,
) -> None:
    """Refuse ``requested`` items of ``what`` over ``limit`` with one sentence.

    Parameters
    ----------
    what : str
        What is counted, plural ("trajectory samples").
    requested : float
        How many the request needs (may be inf or huge: never allocated).
    limit : int or None
        The ceiling (None or 0: none).
    keyword, flag : str
        The API keyword and CLI flag that raise the ceiling (flag None: API only).
    bytes_each, seconds_each : float
        Estimated memory (bytes) and time (s) per item, for the message.
    detail : str
        How the count comes about ("rate 1e+09 Hz × 7.5 s"), for the message.
    fix : str
        What to change instead ("lower --rate"), for the message.
    at_least : bool
        ``requested`` is a lower bound (counting stopped at the ceiling): the message says so.

    Raises
    ------
    ResourceLimitError
    """
    limit = _limit(limit)
    if limit is None:
        return
    try:
        n = float(requested)
    except OverflowError:  # an integer product beyond any float
        n = math.inf
    if not (n > limit or math.isnan(n)):
        return
    count = f"{n:.3g}" if n >= 1e7 or not math.isfinite(n) else f"{int(n):,}"
    cost = []
    if bytes_each:
        cost.append(f"≈ {human_bytes(n * bytes_each)} of memory")
    if seconds_each:
        cost.append(f"≈ {human_seconds(n * seconds_each)}")
    override = f"{flag} N (API {keyword}=N; 0: no ceiling)" if flag else f"{keyword}=N (0 or None: no ceiling)"
    message = (
        f"the request needs {'at least ' if at_least else ''}{count} {what}"
        + (f" ({detail})" if detail else "")
        + f", over the ceiling of {limit:,}"
        + (f" ({' and '.join(cost)})" if cost else "")
        + "; "
        + (f"{fix}, or " if fix else "")
        + f"raise the ceiling with {override} if you mean it"
    )
    raise ResourceLimitError(message, what=what, requested=n, limit=limit, override=override)


def require_samples(count, max_samples=MAX_SAMPLES, *, cost=POSE_COST["linear"], detail="", fix="") -> None:
    """Refuse a trajectory of more than ``max_samples`` samples (``--max-samples``) before sampling it.

    ``count`` is the sample count (or a lower bound of it); ``cost`` the (bytes, seconds) of one
    sample (a :data:`POSE_COST` entry); ``detail`` and ``fix`` as in :func:`require_within`.
    """
    require_within(
        "trajectory samples",
        count,
        max_samples,
        keyword="max_samples",
        flag="--max-samples",
        bytes_each=cost[0],
        seconds_each=cost[1],
        detail=detail,
        fix=fix,
    )


def check_input_file(path, max_rows=MAX_INPUT_ROWS, rows=None, *, counted_all=False) -> None:
    """Refuse an input file of more than ``max_rows`` data rows (0 or None: no ceiling).

    Without ``rows``: by its size, before it is read (more than :data:`MAX_INPUT_BYTES_PER_ROW`
    bytes a row on average); with ``rows`` (the rows read so far): by that count — call it
    when the count passes ``max_rows``; ``counted_all``: ``rows`` is the file's whole count,
    not the count at which reading stopped (the message says "at least" otherwise).

    Raises
    ------
    ResourceLimitError
    """
    from pathlib import Path

    max_rows = _limit(max_rows)
    if max_rows is None:
        return
    if rows is None:
        require_within(
            "bytes of input",
            Path(path).stat().st_size,
            max_rows * MAX_INPUT_BYTES_PER_ROW,
            keyword="max_rows",
            flag="--max-rows",
            detail=f"{path}, for at most {max_rows:,} rows of {MAX_INPUT_BYTES_PER_ROW} bytes",
            fix="split the file",
        )
        return
    require_within(
        "data rows",
        rows,
        max_rows,
        keyword="max_rows",
        flag="--max-rows",
        bytes_each=200,
        seconds_each=5e-6,
        detail=f"in {path}",
        fix="split the file",
        at_least=not counted_all,
    )


def pose_bound(platform) -> np.ndarray:
    """Largest magnitude each pose coordinate of ``platform`` can have, shape (6,): mm, mm, mm, deg ×3.

    Translation: an upper joint ``P_i`` is a leg length ``L_i`` from its slider, and the slider is
    within its stroke of home, so ``|ΔP_i| ≤ 2 L_i + max|stroke_i|``; a rotation moves ``P_i`` by
    at most ``2 r_i`` (``r_i`` its distance from P), so ``|Δp| ≤ 2 L_i + max|stroke_i| + 2 r_i``
    for every leg (the smallest over the legs is taken; compliance changes leg lengths by far
    less than the 10 % margin added).  Rotation: :data:`MAX_ROTATION`.
    """
    L = np.asarray(platform.leg_lengths, dtype=float)
    stroke = np.abs(np.asarray(platform.strokes, dtype=float)).max(axis=1)
    r = np.linalg.norm(np.asarray(platform.platform_joints, dtype=float), axis=1)
    t = 1.1 * float(np.min(2.0 * L + stroke + 2.0 * r))
    return np.array([t, t, t, MAX_ROTATION, MAX_ROTATION, MAX_ROTATION])


def check_plausible(platform, lower, upper, what: str, *, slack: float = 0.0) -> None:
    """Refuse a request whose poses span beyond :func:`pose_bound` before anything is sampled.

    Parameters
    ----------
    lower, upper : array_like, shape (6,)
        Per pose coordinate, the smallest and largest value the request reaches (mm, deg).
    slack : float
        mm added to the translation bound: the offsets of the user's work and command frames
        from the platform's (a user pose of a tool 100 mm above P reads 100 mm more).
    what : str
        What is checked, for the message ("the circle").

    Raises
    ------
    ResourceLimitError
    """
    from .conventions import AXIS_UNITS, POSE_AXES

    bound = pose_bound(platform) + np.r_[np.full(3, float(slack)), np.zeros(3)]
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    reach = np.maximum(np.abs(lo), np.abs(hi))
    bad = np.flatnonzero(~(reach <= bound))
    if bad.size:
        k = int(bad[0])
        name = POSE_AXES[k]
        raise ResourceLimitError(
            f"{what} reaches {name} = {reach[k]:.6g} {AXIS_UNITS[name]}, beyond any pose of platform "
            f"{platform.name} (|{name}| <= {bound[k]:.4g} {AXIS_UNITS[name]}: legs, strokes and joint radii); "
            "nothing was sampled; check the size and centre you gave",
            what=f"{name} extent",
            requested=float(reach[k]),
            limit=float(bound[k]),
            override="none (a geometric bound)",
        )
