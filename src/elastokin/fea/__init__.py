"""FEA verification backend: the whole platform in CalculiX or OpenSeesPy.

::

    import elastokin as ek
    platform = ek.load_platform("hou-6pss")
    ik = ek.fea.inverse(platform, [6, 0, 0, 0, 0, 0])                # CalculiX, large deflection
    ik.actuators                                                        # s1..s6, mm
    fk = ek.fea.forward(platform, ik.actuators, solver="opensees")     # back to the pose
    fk.poses, fk.max_von_mises

* **inverse** — the pose of P prescribed (mm, deg; fixed axes x→y→z about P),
  every slider free along its rail (zero rail force): slider travel and the
  legs' forces on the sliders (``slider_force``; ``rail_force`` along each rail,
  the models' quantity and sign).  This is how the paper's Table II "FEA model" column is defined.
* **forward** — the slider travel prescribed, the platform free and unloaded:
  the pose of P fitted to the deformed upper joints, flexure section forces and
  stresses.

Each analysis is linear (``nlgeom=False``) or large-deflection (``nlgeom=True``,
the default: CalculiX ``NLGEOM``, OpenSees ``Corotational``).  Model, mesh and
conventions: ``docs/fea.md``.
"""

from __future__ import annotations

import time

import numpy as np

from ..errors import ConfigError
from ..platform import Platform
from . import calculix, opensees
from .cantilever import cantilever_compliance_fea
from .mesh import MeshInfo, MeshSpec, PlatformMesh, build_mesh, graded_points
from .results import (
    SECTION_FORCE_COMPONENTS,
    FEAForwardResult,
    FEAInverseResult,
    fit_pose,
    rigid_joint_positions,
)

SOLVERS = {"calculix": calculix, "opensees": opensees}

__all__ = [
    "inverse", "forward", "time_per_pose", "cantilever_compliance_fea", "FEAInverseResult", "FEAForwardResult", "MeshSpec", "MeshInfo",
    "PlatformMesh", "build_mesh", "graded_points", "rigid_joint_positions", "SECTION_FORCE_COMPONENTS", "SOLVERS",
]


def _batch(x, name) -> tuple[np.ndarray, tuple]:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0 or a.shape[-1] != 6 or a.size == 0:
        raise ConfigError(f"{name} must have shape (..., 6) with at least one row, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} contain NaN or infinite values")
    return a.reshape(-1, 6), a.shape[:-1]


def _check(platform, solver, mesh):
    if not isinstance(platform, Platform):
        raise ConfigError(f"expected a Platform (see elastokin.load_platform), got {type(platform).__name__}")
    if solver not in SOLVERS:
        raise ConfigError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
    if mesh is None:
        mesh = MeshSpec()
    if not isinstance(mesh, MeshSpec):
        raise ConfigError(f"mesh must be a MeshSpec, got {type(mesh).__name__}")
    return build_mesh(platform, mesh)


#: Consecutive rows of a CalculiX large-deflection batch closer than this (mm, or degrees) go to
#: separate jobs, each loaded from home (see :func:`_jobs`).
NEAR_DUPLICATE = 1e-2


def _jobs(flat, workers, split_near_duplicates) -> list[np.ndarray]:
    """The batch cut into solver jobs: ``workers`` contiguous chunks, in order.

    Inside one CalculiX job every ``*STEP`` starts from the previous pose, which is faster along
    a path (≈ 1.8× for 30° steps on a circle) but stalls ccx's relative convergence test when two
    consecutive poses nearly coincide ("too many cutbacks", seen for inputs 0.2 µm apart): with
    ``split_near_duplicates`` such a row starts a new job from home.
    """
    chunks = [c for c in np.array_split(flat, min(workers, len(flat))) if len(c)]
    if not split_near_duplicates:
        return chunks
    jobs = []
    for chunk in chunks:
        step = np.abs(np.diff(chunk, axis=0)).max(axis=1) if len(chunk) > 1 else np.array([])
        cuts = np.flatnonzero(step < NEAR_DUPLICATE) + 1
        jobs += np.split(chunk, cuts)
    return jobs


def _solve(solver, platform, mesh, analysis, flat, nlgeom, *, workers=1, keep=None, **options) -> dict:
    """Solver jobs for a batch (see :func:`_jobs`), ``workers`` at a time; raw arrays merged in order.

    Each job is an external process (ccx, or the OpenSees worker), so threads suffice to run them
    side by side.  With ``keep``, job k keeps its work directory in ``keep/part-k``.
    """
    workers = int(workers)
    if workers < 1:
        raise ConfigError(f"workers must be a positive integer, got {workers}")
    jobs = _jobs(flat, workers, split_near_duplicates=solver == "calculix" and nlgeom)
    if len(jobs) == 1:
        return SOLVERS[solver].solve(platform, mesh, analysis, flat, nlgeom, keep=keep, **options)
    from concurrent.futures import ThreadPoolExecutor
    from pathlib import Path

    def job(k):
        part_keep = None if keep is None else Path(keep) / f"part-{k}"
        return SOLVERS[solver].solve(platform, mesh, analysis, jobs[k], nlgeom, keep=part_keep, **options)

    with ThreadPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        parts = list(pool.map(job, range(len(jobs))))
    merged = dict(parts[0])
    for key, value in parts[0].items():
        if isinstance(value, np.ndarray):
            merged[key] = np.concatenate([part[key] for part in parts])
    merged["workdir"] = None if keep is None else Path(keep)
    return merged


def inverse(platform: Platform, poses, *, solver: str = "calculix", nlgeom: bool = True,
            mesh: MeshSpec | None = None, gravity: bool = False, keep=None, timeout: float = 600.0,
            workers: int = 1, **solver_options) -> FEAInverseResult:
    """Slider travel that puts P at each pose, sliders free along their rails.

    Parameters
    ----------
    platform : Platform
    poses : array_like, shape (..., 6)
        ``(x, y, z, rx, ry, rz)`` of P from home: mm and degrees, fixed axes x
        then y then z (``R = Rz·Ry·Rx``), about P.  In a linear analysis the
        angles are prescribed as a small rotation vector (as in the paper and
        :class:`~elastokin.LinearModel`); with ``nlgeom`` the exact rotation.
    solver : {"calculix", "opensees"}
    nlgeom : bool
        Large deflection (default) or linear.
    mesh : MeshSpec, optional
        Refinement; default the converged mesh.
    gravity : bool
        Include the legs' weight (−z, 9.81 m/s²).  Off by default.
    keep : path, optional
        Keep the work directory (deck, solver output) here.
    timeout : float
        s per solver run.
    workers : int
        Solver jobs run side by side (one core each): the batch is split into this many
        contiguous jobs (CalculiX large deflection: also wherever two consecutive rows nearly
        coincide, see ``NEAR_DUPLICATE``).  The problem is elastic and path-independent, so the
        answers do not depend on the split beyond the solver tolerance.
    **solver_options
        Passed to the backend (e.g. ``executable="ccx"``, ``field_controls=``,
        ``increments=`` for CalculiX; ``steps=``, ``tolerance=`` for OpenSees).

    Returns
    -------
    FEAInverseResult
        ``actuators`` shape ``(..., 6)`` mm, ``rail_force`` ``(..., 6)`` N (chain on slider, along the rail), ...

    Raises
    ------
    SolverError
        Solver missing, failed, or not converged (with its output quoted).
    ConfigError
        Malformed input.
    """
    m = _check(platform, solver, mesh)
    flat, lead = _batch(poses, "poses")
    t0 = time.perf_counter()
    raw = _solve(solver, platform, m, "inverse", flat, nlgeom, workers=workers, gravity=gravity, keep=keep,
                 timeout=timeout, **solver_options)
    U = raw["nodes_u"]
    actuators = np.einsum("nia,ia->ni", U[:, m.sliders], platform.directions)
    uppers = m.nodes[m.upper_joints] + U[:, m.upper_joints]
    return _finish(FEAInverseResult, lead, t0, raw, solver, nlgeom, m, poses=flat, actuators=actuators,
                   upper_joints=uppers, platform=platform)


def forward(platform: Platform, actuators, *, solver: str = "calculix", nlgeom: bool = True,
            mesh: MeshSpec | None = None, gravity: bool = False, payload=None, stresses: bool = True,
            keep=None, timeout: float = 600.0, workers: int = 1, **solver_options) -> FEAForwardResult:
    """Pose of P for prescribed slider travel, platform free.

    Parameters
    ----------
    platform : Platform
    actuators : array_like, shape (..., 6)
        Slider travel s1..s6 along the rails from home, mm.
    solver, nlgeom, mesh, gravity, keep, timeout, workers, **solver_options
        As for :func:`inverse`.
    payload : array_like, shape (6,), optional
        Wrench at P, base frame, ``[fx, fy, fz, mx, my, mz]`` N and N·mm.  Off by default.
    stresses : bool
        Compute flexure section forces and von Mises stresses (default True).

    Returns
    -------
    FEAForwardResult
        ``poses`` shape ``(..., 6)`` (mm, deg; fitted to the deformed upper
        joints), ``flexure_forces`` ``(..., 6, 2, 2, 4)``, ``max_von_mises``
        ``(..., 6, 2)`` MPa, ...
    """
    m = _check(platform, solver, mesh)
    flat, lead = _batch(actuators, "actuators")
    t0 = time.perf_counter()
    raw = _solve(solver, platform, m, "forward", flat, nlgeom, workers=workers, gravity=gravity,
                 payload=payload, stresses=stresses, keep=keep, timeout=timeout, **solver_options)
    U = raw["nodes_u"]
    uppers = m.nodes[m.upper_joints] + U[:, m.upper_joints]
    poses, residual = fit_pose(platform, uppers, nlgeom)
    n = len(flat)
    extra = dict(fit_residual=residual,
                 flexure_forces=raw.get("flexure_forces", np.full((n, 6, 2, 2, 4), np.nan)),
                 max_von_mises=raw.get("max_von_mises", np.full((n, 6, 2), np.nan)))
    actual = np.einsum("nia,ia->ni", U[:, m.sliders], platform.directions)
    return _finish(FEAForwardResult, lead, t0, raw, solver, nlgeom, m, poses=poses, actuators=actual,
                   upper_joints=uppers, platform=platform, **extra)


def _finish(cls, lead, t0, raw, solver, nlgeom, mesh, platform, **arrays):
    # the backends read the support reaction on each slider node; the slider is massless, so the
    # chain exerts the opposite force on it (the models' sign, docs/conventions.md)
    slider_force = -raw["slider_reactions"]
    arrays["slider_force"] = slider_force
    arrays["rail_force"] = np.einsum("nia,ia->ni", slider_force, platform.directions)
    n = slider_force.shape[0]
    shaped = {k: np.asarray(v).reshape(lead + np.asarray(v).shape[1:]) for k, v in arrays.items()}
    for v in shaped.values():
        v.setflags(write=False)
    wall = time.perf_counter() - t0
    return cls(solver=solver, solver_version=raw["solver_version"], nlgeom=bool(nlgeom), mesh=mesh.info(),
               wall_time=wall, wall_time_per_pose=wall / n, workdir=raw.get("workdir"), **shaped)


def time_per_pose(platform: Platform, analysis: str = "inverse", *, solver: str = "calculix",
                  nlgeom: bool = True, values=None, **options) -> float:
    """Wall time per pose of one FEA batch, s (for ``make bench``).

    Parameters
    ----------
    analysis : {"inverse", "forward"}
    values : array_like, shape (n, 6), optional
        Poses or actuator sets; default the paper's Table II poses (inverse)
        or their linear-model actuators (forward).
    """
    from ..paper import TABLE2_FEA, TABLE2_POSES

    if analysis not in ("inverse", "forward"):
        raise ConfigError(f"analysis must be 'inverse' or 'forward', got {analysis!r}")
    if values is None:
        values = TABLE2_POSES if analysis == "inverse" else TABLE2_FEA
    fn = inverse if analysis == "inverse" else forward
    return fn(platform, values, solver=solver, nlgeom=nlgeom, **options).wall_time_per_pose
