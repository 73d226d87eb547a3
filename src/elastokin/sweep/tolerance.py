"""Tolerance sweep: how far an as-built platform lands from the pose the nominal model commands.

For each pose the nominal model's inverse kinematics gives slider inputs ``s``; each seeded
as-built variant (:mod:`.variants`) is driven forward with the same ``s``; the pose error is
``FK_variant(s) - pose``.  The reported errors are the translational error of P,
``|Δx, Δy, Δz|`` (µm), and the rotational error, the angle of ``R_reached R_commandedᵀ`` (µrad).
With ``calibrated=True`` each variant is also homed and calibrated from simulated measurements
(:mod:`.calibrated`) and driven with its calibrated model: the errors after calibration are
reported next to the errors before.  The sensitivity ranking is a first-order variance decomposition by linear
regression (standardised regression coefficients): every error component ``Δx, Δy, Δz`` at
every pose (and, for ``sensitivity_rotation``, each component of the rotation error vector) is
regressed on the 66 drawn deviations over the converged variants; the share of
a tolerance parameter (e.g. ``"rail[3]"``) is the variance its coordinates explain to first
order, ``Σ b² var(δ)``, over the total variance of the error components, scaled so that the
shares add up to the regression's R² (≤ 1; the rest is interaction and non-linearity; the
scaling absorbs the small sample correlations of the independently drawn deviations).
"""

from __future__ import annotations

import time
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np

from .._model_options import check_model_options, model_factory
from .._version import __version__
from ..errors import ConfigError
from ..platform import Platform
from ..resources import MAX_SWEEP_EVALUATIONS, MAX_WORKERS, POSE_COST, require_within
from ..transforms import rotation_vector_between
from .calibrated import CalibrationSettings, calibrate_variant, noise_rng
from .calibrated import plan as calibration_plan
from .execution import OrderedSink, check_workers, run_chunks
from .parquet import ParquetStream
from .variants import Tolerances, deviation_columns, draw, parameter_names, variant_seeds

POSE_COLUMNS = ("x_mm", "y_mm", "z_mm", "rx_deg", "ry_deg", "rz_deg")
ERROR_COLUMNS = ("dx_mm", "dy_mm", "dz_mm", "drx_deg", "dry_deg", "drz_deg")


@dataclass(frozen=True)
class ToleranceResult:
    """Statistics of a tolerance sweep (the rows themselves are in the Parquet file).

    Attributes
    ----------
    error : ndarray, shape (samples, n, 6)
        Pose error of each variant at each pose, mm and degrees; NaN where not ``"ok"``.
    status : ndarray of str, shape (samples, n)
        The forward solve's status per variant and pose (``"ok"``, ``"not-converged"``, ...).
    deviations : ndarray, shape (samples, 66)
        Drawn errors, :func:`~elastokin.sweep.variants.deviation_columns` order.
    error_um : dict
        ``rms``, ``p95``, ``max`` of the translational error over every converged row, µm.
    per_pose_um : dict of str -> ndarray, shape (n,)
        The same statistics per pose.
    sensitivity : list of dict
        ``{"parameter", "share"}``, largest share first; empty when there are fewer converged
        variants than deviation coordinates + 2 (see ``sensitivity_note``).
    failed : int
        Rows (variant × pose) whose forward solve did not return ``"ok"``; they are recorded
        in the file with their status and left out of every statistic.
    error_urad : dict
        ``rms``, ``p95``, ``max`` of the rotational error (angle of ``R_reached R_commandedᵀ``)
        over every converged row, µrad.
    sensitivity_rotation : list of dict
        The ranking of the rotational error (the three components of its rotation vector).
    calibrated : bool
    error_calibrated : ndarray, shape (samples, n, 6), or None
        Pose error after each variant's calibration (mm, degrees; NaN where not ``"ok"``).
    status_calibrated : ndarray of str, shape (samples, n), or None
        ``"ok"``, a solve status, or ``"calibration-failed"`` (reason in ``calibration_reason``).
    error_um_calibrated, error_urad_calibrated : dict or None
        The statistics after calibration, over the rows converged after calibration.
    failed_calibrated : int
        Rows not ``"ok"`` after calibration (kept, left out of the statistics).
    calibration_reason : ndarray of str, shape (samples,), or None
        Why a variant could not be calibrated ("" when it was).
    calibration_residual_um : ndarray, shape (samples,), or None
        RMS translational residual of each variant's fit, µm (≈ the noise when the fit worked).
    calibration_home_um : ndarray, shape (samples,), or None
        Translational distance of P from home at the zeroed readings after the homing, µm.
    sensitivity_calibrated : list of dict or None
        The translational ranking of the errors after calibration.  The error left is mostly the
        instrument's noise: read it only with many more variants than the 66 coordinates (a
        regression over n variants explains ≈ 66/(n − 1) of pure noise).
    chunks_in_process : int
        With ``cluster="local"``: chunks this process computed while the cluster started
        (:func:`~elastokin.sweep.execution.run_chunks`); 0 otherwise.
    """

    poses: np.ndarray
    error: np.ndarray
    status: np.ndarray
    deviations: np.ndarray
    error_um: dict
    per_pose_um: dict
    sensitivity: list
    sensitivity_note: str
    failed: int
    engine: str
    workers: int
    elapsed_s: float
    error_urad: dict
    sensitivity_rotation: list
    calibrated: bool = False
    error_calibrated: np.ndarray | None = None
    status_calibrated: np.ndarray | None = None
    error_um_calibrated: dict | None = None
    error_urad_calibrated: dict | None = None
    failed_calibrated: int = 0
    calibration_reason: np.ndarray | None = None
    calibration_residual_um: np.ndarray | None = None
    calibration_home_um: np.ndarray | None = None
    calibration_settings: dict | None = None
    sensitivity_calibrated: list | None = None
    chunks_in_process: int = 0

    @property
    def samples(self) -> int:
        return int(self.error.shape[0])

    def to_json(self) -> dict:
        """The ``elastokin sweep tolerance --json`` document."""
        doc = {
            "engine": self.engine,
            "workers": self.workers,
            "samples": self.samples,
            "poses": int(self.poses.shape[0]),
            "elapsed_s": self.elapsed_s,
            "chunks_in_process": self.chunks_in_process,
            "error_um": self.error_um,
            "sensitivity": self.sensitivity,
            "failed": self.failed,
            "error_urad": self.error_urad,
            "sensitivity_rotation": self.sensitivity_rotation,
            "calibrated": self.calibrated,
        }
        if self.calibrated:
            doc.update(
                error_um_calibrated=self.error_um_calibrated,
                error_urad_calibrated=self.error_urad_calibrated,
                failed_calibrated=self.failed_calibrated,
                sensitivity_calibrated=self.sensitivity_calibrated,
                calibration=self.calibration_settings,
            )
        return doc


def tolerance(
    platform: Platform,
    tolerances: Tolerances,
    poses,
    *,
    samples: int,
    model="nonlinear",
    seed,
    calibrated: bool = False,
    calibration: CalibrationSettings | None = None,
    model_options=None,
    cluster="local",
    scheduler=None,
    workers=None,
    chunk_size: int = 64,
    output=None,
    progress=False,
    max_cells=MAX_SWEEP_EVALUATIONS,
    max_workers=MAX_WORKERS,
) -> ToleranceResult:
    """Seeded as-built variants driven with the nominal model's inputs: pose error and its causes.

    Parameters
    ----------
    platform : Platform
        The design (the nominal model's platform).
    tolerances : Tolerances
        σ of each manufacturing error (mm, degrees, relative).
    poses : array_like, shape (n, 6)
        Commanded poses, mm and degrees.
    samples : int
        Number of as-built variants.
    model : str
        ``"nonlinear"``, ``"linear"`` or ``"rigid"`` (a name in ``elastokin.MODELS``): used for
        the nominal inverse and each variant's forward.
    seed : int
        Variant ``k`` draws from ``SeedSequence(seed).spawn(samples)[k]``.
    calibrated : bool
        Also home and calibrate each variant from simulated 6-DOF measurements (``ek.calibrate``
        with ``model``) and drive it with its calibrated model (:mod:`elastokin.sweep.calibrated`);
        the errors after calibration are reported next to those before.
    calibration : CalibrationSettings, optional
        Measurement poses, noise, fit parameters and iterations (defaults: 12 poses, 0.1 µm /
        1e-4°, geometry, 4 iterations).  Only with ``calibrated=True``.
    model_options : dict, optional
        Keyword arguments of the model class (e.g. ``{"shear": True}``: shear-deformable legs, or
        ``{"max_iterations": 10}``), for the nominal inverse, each variant's forward and, with
        ``calibrated=True``, the fit (``ek.calibrate``'s ``model_options``) and the calibrated
        model's commands.  An option the model does not take is a ConfigError naming those it does.
    cluster, scheduler, workers :
        Where the chunks run (:func:`~elastokin.sweep.execution.run_chunks`).
    chunk_size : int
        Variants per chunk (does not change any number).  64 (≈ 0.6 s of nonlinear work at 50 poses,
        ≈ 0.33 s at the CLI's 13) keeps Dask's per-chunk cost near 5 %; 8 spent 14 % (bench, 2 workers).
    output : path, optional
        Parquet file: one row per variant × pose (columns in :func:`row_columns`), the sweep's
        parameters in its metadata.
    progress : bool or callable
    max_cells : int or None
        Ceiling on ``samples × n`` forward solves, checked first (default
        :data:`elastokin.resources.MAX_SWEEP_EVALUATIONS`; 0 or None: none).
    max_workers : int or None
        Ceiling on an explicit ``workers`` of the local cluster, checked first (default
        :data:`elastokin.resources.MAX_WORKERS`; 0 or None: none).

    Returns
    -------
    ToleranceResult
    """
    from ..models import MODELS

    if not isinstance(tolerances, Tolerances):
        raise ConfigError(f"tolerances must be an elastokin.sweep.Tolerances, got {type(tolerances).__name__}")
    if model not in MODELS:
        raise ConfigError(f"model must be one of {', '.join(map(repr, sorted(MODELS)))}, got {model!r}")
    samples, chunk_size = _positive_int(samples, "samples"), _positive_int(chunk_size, "chunk_size")
    check_workers(workers, max_workers)
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 6 or poses.shape[0] == 0 or not np.isfinite(poses).all():
        raise ConfigError(f"poses must be a finite array of shape (n, 6) (mm, degrees), got shape {poses.shape}")
    require_within(
        "sweep evaluations",
        samples * len(poses),
        max_cells,
        keyword="max_cells",
        flag="--max-cells",
        bytes_each=POSE_COST[model][0] if model in POSE_COST else 0,
        seconds_each=POSE_COST[model][1] if model in POSE_COST else 0,
        detail=f"{samples} samples × {len(poses)} poses",
        fix="lower --samples or give fewer poses",
    )
    options = check_model_options(model, model_options)
    if calibration is not None and not isinstance(calibration, CalibrationSettings):
        raise ConfigError(
            f"calibration must be an elastokin.sweep.CalibrationSettings, got {type(calibration).__name__}"
        )
    settings = (calibration or CalibrationSettings()) if calibrated else None
    actuators = model_factory(model, options, platform)(platform).inverse(poses)
    cal_plan = calibration_plan(platform, settings, model) if calibrated else None

    seeds = variant_seeds(seed, samples)
    starts = range(0, samples, chunk_size)
    chunks = [
        (platform, tolerances, poses, actuators, model, options, k, seeds[k : k + chunk_size], settings, cal_plan)
        for k in starts
    ]
    parts = []
    parameters = {
        "kind": "tolerance",
        "elastokin": __version__,
        "platform": platform.name,
        "platform_toml": platform.to_toml(),
        "tolerances": tolerances.as_dict(),
        "poses": poses,
        "samples": samples,
        "seed": seed,
        "model": model,
        "model_options": options,
        "calibrated": calibrated,
        "calibration": settings.as_dict() if calibrated else None,
        "chunk_size": chunk_size,
    }
    t0 = time.perf_counter()
    with ParquetStream(output, parameters) if output is not None else nullcontext() as stream:

        def write(part):
            parts.append(part)
            if stream is not None:
                stream.write(row_columns(part, poses))

        execution = run_chunks(
            _tolerance_chunk,
            chunks,
            cluster=cluster,
            scheduler=scheduler,
            workers=workers,
            warm=_Warm(platform, model, options, actuators[:1]),
            on_result=OrderedSink(write),
            progress=progress,
            # A calibration's SVDs add in an order that follows the BLAS thread count (one in a
            # Dask worker, maybe more here): its chunks all go to the workers, so that which chunk
            # ran where never shows in the numbers (docs/sweep.md, "Calibrated sweeps").
            compute_while_starting=not calibrated,
        )
    joined = {key: np.concatenate([p[key] for p in parts]) for key in parts[0] if key != "first"}
    error, status, deviations = joined["error"], joined["status"], joined["deviations"]
    ok = status == "ok"
    um = 1e3 * np.linalg.norm(error[..., :3], axis=-1)
    rotation = rotation_error(poses, error)
    sensitivity, note = sensitivity_ranking(error[..., :3], deviations, ok)
    sensitivity_rotation, _ = sensitivity_ranking(rotation, deviations, ok)
    after = {}
    if calibrated:
        ok_cal = joined["status_calibrated"] == "ok"
        after = {
            "error_calibrated": joined["error_calibrated"],
            "status_calibrated": joined["status_calibrated"],
            "error_um_calibrated": _stats(1e3 * np.linalg.norm(joined["error_calibrated"][..., :3], axis=-1)[ok_cal]),
            "error_urad_calibrated": _stats(
                1e6 * np.linalg.norm(rotation_error(poses, joined["error_calibrated"]), axis=-1)[ok_cal]
            ),
            "failed_calibrated": int((~ok_cal).sum()),
            "calibration_reason": joined["calibration_reason"],
            "calibration_residual_um": joined["calibration_residual_um"],
            "calibration_home_um": joined["calibration_home_um"],
            "calibration_settings": settings.as_dict(),
            "sensitivity_calibrated": sensitivity_ranking(joined["error_calibrated"][..., :3], deviations, ok_cal)[0],
        }
    return ToleranceResult(
        poses=poses,
        error=error,
        status=status,
        deviations=deviations,
        error_um=_stats(um[ok]),
        per_pose_um={
            key: np.array([_stats(um[:, j][ok[:, j]])[key] for j in range(poses.shape[0])])
            for key in ("rms", "p95", "max")
        },
        sensitivity=sensitivity,
        sensitivity_note=note,
        failed=int((~ok).sum()),
        engine=execution.engine,
        workers=execution.workers,
        elapsed_s=time.perf_counter() - t0,
        error_urad=_stats(1e6 * np.linalg.norm(rotation, axis=-1)[ok]),
        sensitivity_rotation=sensitivity_rotation,
        calibrated=bool(calibrated),
        chunks_in_process=execution.chunks_in_process,
        **after,
    )


def rotation_error(poses, error) -> np.ndarray:
    """Rotation vector of ``R_reached R_commandedᵀ`` (base frame), rad, shape ``error.shape[:-1] + (3,)``.

    Parameters
    ----------
    poses : ndarray, shape (n, 6)
        Commanded poses, mm and degrees (fixed axes x→y→z).
    error : ndarray, shape (..., n, 6)
        Reached − commanded, mm and degrees; NaN rows give NaN.
    """
    return rotation_vector_between(error[..., 3:] + poses[:, 3:], poses[:, 3:])


def _tolerance_chunk(
    platform, tolerances, poses, actuators, model, options, first, seeds, settings=None, cal_plan=None
) -> dict:
    """Variants ``first, first+1, ...`` (one per seed): errors, statuses, deviations (picklable);
    with ``settings`` also the errors after each variant's calibration."""
    from ..models import MODELS

    k, n = len(seeds), poses.shape[0]
    error = np.full((k, n, 6), np.nan)
    status = np.empty((k, n), dtype=object)
    deviations = np.empty((k, len(deviation_columns())))
    out = {"first": first, "error": error, "deviations": deviations}
    if settings is not None:
        out["error_calibrated"] = np.full((k, n, 6), np.nan)
        out["status_calibrated"] = np.empty((k, n), dtype=object)
        out["calibration_reason"] = np.empty(k, dtype=object)
        out["calibration_residual_um"] = np.full(k, np.nan)
        out["calibration_home_um"] = np.full(k, np.nan)
    for i, s in enumerate(seeds):
        variant, slider_offset, deviations[i] = draw(platform, tolerances, s)
        variant_model = MODELS[model](variant, **options)
        result = variant_model.solve_forward(actuators + slider_offset)
        ok = result.status == "ok"
        error[i][ok] = result.poses[ok] - poses[ok]
        status[i] = result.status
        if settings is not None:

            def machine(readings, _model=variant_model, _offset=slider_offset):
                return _model.solve_forward(readings + _offset)

            cal = calibrate_variant(platform, machine, cal_plan, poses, model, options, settings, noise_rng(s))
            ok = cal["status"] == "ok"
            out["error_calibrated"][i][ok] = cal["poses"][ok] - poses[ok]
            out["status_calibrated"][i] = cal["status"]
            out["calibration_reason"][i] = cal["reason"]
            out["calibration_residual_um"][i] = cal["residual_um"]
            out["calibration_home_um"][i] = cal["home_um"]
    out["status"] = status.astype(str)
    if settings is not None:
        out["status_calibrated"] = out["status_calibrated"].astype(str)
        out["calibration_reason"] = out["calibration_reason"].astype(str)
    return out


class _Warm:
    """Run once per worker: one forward solve of the nominal model loads the (numba) kernels."""

    def __init__(self, platform, model, options, actuators):
        self.args = platform, model, options, actuators

    def __call__(self):
        from ..models import MODELS

        platform, model, options, actuators = self.args
        MODELS[model](platform, **options).solve_forward(actuators)


def row_columns(part: dict, poses: np.ndarray) -> dict:
    """One chunk as Parquet columns: a row per variant × pose (units in the names)."""
    k, n = part["error"].shape[:2]
    err = part["error"].reshape(-1, 6)
    columns = {"variant": np.repeat(np.arange(part["first"], part["first"] + k), n), "pose": np.tile(np.arange(n), k)}
    columns.update({name: np.tile(poses[:, j], k) for j, name in enumerate(POSE_COLUMNS)})
    columns.update({name: err[:, j] for j, name in enumerate(ERROR_COLUMNS)})
    columns["error_um"] = 1e3 * np.linalg.norm(err[:, :3], axis=1)
    columns["error_urad"] = 1e6 * np.linalg.norm(rotation_error(poses, part["error"]), axis=-1).reshape(-1)
    columns["status"] = part["status"].reshape(-1)
    if "error_calibrated" in part:
        cal = part["error_calibrated"].reshape(-1, 6)
        columns.update({f"{name}_calibrated": cal[:, j] for j, name in enumerate(ERROR_COLUMNS)})
        columns["error_um_calibrated"] = 1e3 * np.linalg.norm(cal[:, :3], axis=1)
        columns["error_urad_calibrated"] = 1e6 * np.linalg.norm(
            rotation_error(poses, part["error_calibrated"]), axis=-1
        ).reshape(-1)
        columns["status_calibrated"] = part["status_calibrated"].reshape(-1)
        columns["calibration_residual_um"] = np.repeat(part["calibration_residual_um"], n)
        columns["calibration_home_um"] = np.repeat(part["calibration_home_um"], n)
        columns["calibration_reason"] = np.repeat(part["calibration_reason"], n)
    columns.update({name: np.repeat(part["deviations"][:, j], n) for j, (name, _) in enumerate(deviation_columns())})
    return columns


def sensitivity_ranking(error, deviations, ok) -> tuple[list, str]:
    """Share of the error variance per tolerance parameter (first-order regression decomposition).

    Parameters
    ----------
    error : ndarray, shape (samples, n, k)
        Error components per variant and pose (e.g. Δx, Δy, Δz in mm).
    deviations : ndarray, shape (samples, 66)
    ok : ndarray of bool, shape (samples, n)
        Only variants converged at every pose enter.

    Returns
    -------
    ranking : list of dict
        ``{"parameter": "rail[3]", "share": 0.93}``, largest first; parameters whose σ is 0
        are left out.
    note : str
        Why the ranking is empty, or "".
    """
    rows = ok.all(axis=1)
    X = deviations[rows]
    varying = X.std(axis=0) > 0
    X = X[:, varying] - X[:, varying].mean(axis=0)
    groups = np.array([p for _, p in deviation_columns()])[varying]
    if X.shape[0] < X.shape[1] + 2:
        return [], (
            f"sensitivity needs more converged variants than deviation coordinates + 1 "
            f"({X.shape[0]} variants, {X.shape[1]} coordinates); raise samples"
        )
    Y = error[rows].reshape(X.shape[0], -1)
    Y = Y - Y.mean(axis=0)
    total = float((Y**2).sum())
    if total == 0.0:
        return [], "every variant has the same error; nothing to rank"
    B, *_ = np.linalg.lstsq(X, Y, rcond=None)
    r2 = 1.0 - float(((Y - X @ B) ** 2).sum()) / total
    first_order = (B**2).sum(axis=1) * (X**2).sum(axis=0)  # Σ_k b_jk² Σ_i δ_ij²
    scale = max(r2, 0.0) / first_order.sum()
    share = {p: float(scale * first_order[groups == p].sum()) for p in parameter_names() if np.any(groups == p)}
    ranking = sorted(({"parameter": p, "share": v} for p, v in share.items()), key=lambda d: -d["share"])
    return ranking, ""


def _stats(values) -> dict:
    if values.size == 0:
        return {"rms": float("nan"), "p95": float("nan"), "max": float("nan")}
    return {
        "rms": float(np.sqrt(np.mean(values**2))),
        "p95": float(np.percentile(values, 95)),
        "max": float(values.max()),
    }


def _positive_int(value, name) -> int:
    try:
        ok = not isinstance(value, bool) and int(value) == value and int(value) >= 1
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigError(f"{name} must be a positive integer, got {value!r}")
    return int(value)
