"""Rerun the paper's Sections IV–V on a platform: the numbers behind ``elastokin reproduce``.

:func:`reproduce` computes every section of the report as plain data (JSON-ready lists and
dicts, mm / µm / MPa as named in the keys); :mod:`elastokin.report` draws and writes it.

Sections
--------
1. ``table2`` — Table II's five poses through every model and (unless quick) CalculiX.
2. ``forward_check`` — Figs. 6–7: each model's inputs for x = 6 and y = 6 mm driven through a
   forward analysis (CalculiX linear and NLGEOM; the nonlinear model always).
3. ``circle`` — Figs. 8–9: a 6 mm circle in the xy-plane, inputs from the linear and the
   nonlinear model driven through the nonlinear forward model (and CalculiX NLGEOM at a subset).
4. ``experiment`` — Figs. 13–16: the displacement a laser interferometer on the commanded axis
   would read on the nonlinear platform, beside the paper's measurements.
5. ``stresses`` / ``stiffness`` — max von Mises per flexure along the circle; 6×6 stiffness.
"""

from __future__ import annotations

import hashlib
import json
import math
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Callable

import numpy as np

from . import paper
from .models import LinearModel, RigidModel
from .platform import Platform

#: Circle of Figs. 8–9: radius (mm), points on the model track, points checked with CalculiX.
CIRCLE_RADIUS = 6.0
CIRCLE_POINTS = 72
CIRCLE_FEA_POINTS = 12
CIRCLE_STRIDE = CIRCLE_POINTS // CIRCLE_FEA_POINTS

#: CalculiX jobs run side by side (one core each; the machine this was built for has two).
FEA_WORKERS = 2

#: Deviations above this are highlighted in the report, µm.
HIGHLIGHT_UM = 1.0


def _nonlinear(platform, ik_mode="equilibrium"):
    from .models.nonlinear import NonlinearModel

    return NonlinearModel(platform, ik_mode=ik_mode)


class _FEA:
    """CalculiX runs with a JSON cache on disk (``--quick`` reads it, never runs the solver).

    Runs whose inputs do not need the nonlinear model can be :meth:`prefetch`-ed: they start in a
    background thread (the solver processes run outside Python) while the nonlinear model's
    kernels compile, which uses one core.
    """

    def __init__(self, platform: Platform, cache_path: Path | None, run_solver: bool, progress):
        self.platform = platform
        self.cache_path = cache_path
        self.run_solver = run_solver
        self.progress = progress
        self.key = hashlib.sha256(platform.to_toml().encode()).hexdigest()[:16]
        self.cache = {}
        if cache_path is not None and cache_path.is_file():
            data = json.loads(cache_path.read_text())
            if data.get("platform_key") == self.key:
                self.cache = data.get("runs", {})
        self.used = False
        self.meta = {}
        self._lock = threading.Lock()
        self._pool = None
        self._pending = {}

    def _key(self, analysis, values, nlgeom) -> str:
        text = f"{analysis}|{'nlgeom' if nlgeom else 'linear'}|" + ",".join(f"{v:.9f}" for v in values.ravel())
        return hashlib.sha256(text.encode()).hexdigest()[:24]

    def prefetch(self, analysis: str, values, nlgeom: bool, label: str) -> None:
        """Start a run in the background; :meth:`__call__` with the same request collects it."""
        values = np.asarray(values, dtype=float)
        key = self._key(analysis, values, nlgeom)
        if not self.run_solver or key in self.cache or key in self._pending:
            return
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1)
        self._pending[key] = self._pool.submit(self._run, key, analysis, values, nlgeom, label)

    def __call__(self, analysis: str, values, nlgeom: bool, label: str):
        """Results of one batch (dict with 'actuators' or 'poses', 'max_von_mises'), or None."""
        values = np.asarray(values, dtype=float)
        key = self._key(analysis, values, nlgeom)
        if key in self._pending:
            return self._pending.pop(key).result()
        if key in self.cache:
            self.used = True
            return {k: np.array(v) for k, v in self.cache[key].items()}
        if not self.run_solver:
            return None
        return self._run(key, analysis, values, nlgeom, label)

    def _run(self, key, analysis, values, nlgeom, label) -> dict:
        from . import fea

        self.progress(f"CalculiX {'NLGEOM' if nlgeom else 'linear'} {analysis}: {label}")
        fn = fea.inverse if analysis == "inverse" else fea.forward
        res = fn(self.platform, values, solver="calculix", nlgeom=nlgeom, workers=FEA_WORKERS)
        out = {"actuators": res.actuators, "poses": res.poses}
        if analysis == "forward":
            out["max_von_mises"] = res.max_von_mises
        with self._lock:
            times = {**self.meta.get("seconds_per_pose", {}),
                     f"{analysis}-{'nlgeom' if nlgeom else 'linear'}": res.wall_time_per_pose * FEA_WORKERS}
            self.meta = {"solver": res.solver, "solver_version": res.solver_version, "mesh": str(res.mesh),
                         "workers": FEA_WORKERS, "seconds_per_pose": times}
            self.cache[key] = {k: np.asarray(v).tolist() for k, v in out.items()}
            self.used = True
            if self.cache_path is not None:
                self.cache_path.write_text(json.dumps({"platform_key": self.key, "runs": self.cache}))
        return out

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


def reproduce(platform: Platform, *, quick: bool = False, cache_dir: Path | None = None,
              progress: Callable[[str], None] | None = None) -> dict:
    """Every number of the reproduction report.

    Parameters
    ----------
    platform : Platform
    quick : bool
        Skip the FEA runs: use CalculiX results cached in ``cache_dir`` from an earlier full run
        of the same platform where there are any, model-only results elsewhere.
    cache_dir : Path, optional
        Where ``fea_cache.json`` lives.
    progress : callable, optional
        Called with a short label before each step (drives the progress bar).

    Returns
    -------
    dict
        JSON-ready: ``table2``, ``forward_check``, ``circle``, ``experiment``, ``stresses``,
        ``stiffness``, ``fea`` (solver and timing, or None), ``quick``.
    """
    progress = progress or (lambda label: None)
    fea_run = _FEA(platform, (cache_dir / "fea_cache.json") if cache_dir else None, not quick, progress)
    models = {
        "linear": LinearModel(platform),
        "linear_free_sliders": LinearModel(platform, actuator_compliance=math.inf),
        "rigid": RigidModel(platform),
    }
    try:
        # FEA runs that need no nonlinear input go first, beside the kernels' compilation
        poses = np.array(paper.TABLE2_POSES)
        for nlgeom in (False, True):
            fea_run.prefetch("inverse", poses, nlgeom, "Table II poses")
        for axis, inputs in _forward_check_inputs(models).items():
            for nlgeom in (False, True):
                fea_run.prefetch("forward", inputs, nlgeom, f"{axis} = 6 mm, linear-model inputs")
        fea_run.prefetch("forward", _circle_linear_inputs(models)[::CIRCLE_STRIDE], True, "circle, linear inputs")
        models["nonlinear_equilibrium"] = _nonlinear(platform, "equilibrium")
        models["nonlinear_free_sliders"] = _nonlinear(platform, "free-sliders")
        plant = models["nonlinear_equilibrium"]  # the "real" platform: sliders held, platform free

        progress("Table II through the models")
        table2 = _table2(models, fea_run)
        progress("forward check (Figs. 6-7)")
        forward_check = _forward_check(models, plant, fea_run, table2)
        progress("circular track (Figs. 8-9)")
        circle = _circle(models, plant, fea_run)
        progress("experiment (Figs. 13-16)")
        experiment = _experiment(models, plant)
        progress("stiffness")
        k = models["linear"].stiffness()
    finally:
        fea_run.close()
    fea_meta = dict(fea_run.meta) if fea_run.used else None
    if fea_meta is not None and quick:
        fea_meta["cached"] = True
    return {
        "platform": platform.name,
        "quick": bool(quick),
        "fea": fea_meta,
        "table2": table2,
        "forward_check": forward_check,
        "circle": circle,
        "experiment": experiment,
        "stresses": circle.pop("_stresses"),
        "stiffness": {
            "platform": k.platform.tolist(),
            "units": "[translation, rotation] order: N/mm | N/rad ; N/rad | N*mm/rad",
            "leg_axial_N_per_mm": k.leg_axial.tolist(),
            "leg_lateral_N_per_mm": k.leg_lateral.tolist(),
        },
    }


def _table2(models, fea_run) -> list[dict]:
    poses = np.array(paper.TABLE2_POSES)
    columns = {
        "paper_elastokinematic": np.array(paper.TABLE2_ELASTOKINEMATIC),
        "paper_fea": np.array(paper.TABLE2_FEA),
    }
    for name, model in models.items():
        columns[name] = model.inverse(poses, check_limits=False)
    for nlgeom in (False, True):
        res = fea_run("inverse", poses, nlgeom, "Table II poses")
        if res is not None:
            columns["calculix_nlgeom" if nlgeom else "calculix_linear"] = res["actuators"]
    return [{"pose": poses[k].tolist(), **{c: v[k].tolist() for c, v in columns.items()}} for k in range(len(poses))]


def _forward_check_inputs(models) -> dict:
    """The inputs for x = 6 and y = 6 mm that need no nonlinear model (paper columns, LinearModel)."""
    out = {}
    for axis, row in (("x", 0), ("y", 1)):
        pose = np.zeros(6)
        pose[row] = 6.0
        out[axis] = np.array([paper.TABLE2_ELASTOKINEMATIC[row], paper.TABLE2_FEA[row],
                              models["linear"].inverse(pose, check_limits=False)])
    return out


FORWARD_CHECK_INPUTS = ("paper_elastokinematic", "paper_fea", "linear", "nonlinear_equilibrium",
                        "nonlinear_free_sliders")


def _forward_check(models, plant, fea_run, table2) -> list[dict]:
    """Inputs for x = 6 and y = 6 mm from each model through the forward analyses (Figs. 6–7)."""
    out = []
    for (axis, linear_inputs), row in zip(_forward_check_inputs(models).items(), (0, 1)):
        commanded = np.zeros(6)
        commanded[row] = 6.0
        nonlinear_inputs = np.array([table2[row]["nonlinear_equilibrium"], table2[row]["nonlinear_free_sliders"]])
        stack = np.r_[linear_inputs, nonlinear_inputs]
        names = FORWARD_CHECK_INPUTS
        reached = {"nonlinear_model": plant.forward(stack, check_limits=False)}
        for nlgeom in (False, True):
            parts = [fea_run("forward", linear_inputs, nlgeom, f"{axis} = 6 mm, linear-model inputs"),
                     fea_run("forward", nonlinear_inputs, nlgeom, f"{axis} = 6 mm, nonlinear-model inputs")]
            if all(p is not None for p in parts):
                reached["calculix_nlgeom" if nlgeom else "calculix_linear"] = np.r_[parts[0]["poses"], parts[1]["poses"]]
        entry = {"axis": axis, "commanded": commanded.tolist(),
                 "paper": paper.FORWARD_CHECK[axis], "inputs": {n: stack[k].tolist() for k, n in enumerate(names)},
                 "reached": {}, "error_um": {}}
        for through, poses in reached.items():
            entry["reached"][through] = {n: poses[k].tolist() for k, n in enumerate(names)}
            entry["error_um"][through] = {n: 1e3 * float(np.linalg.norm(poses[k, :3] - commanded[:3]))
                                          for k, n in enumerate(names)}
        out.append(entry)
    return out


def circle_poses(n=CIRCLE_POINTS, radius=CIRCLE_RADIUS) -> tuple[np.ndarray, np.ndarray]:
    """Angles (deg) and poses of the circular track of Figs. 8–9 (xy-plane, centre home)."""
    angle = np.arange(n) * 360.0 / n
    poses = np.zeros((n, 6))
    poses[:, 0] = radius * np.cos(np.radians(angle))
    poses[:, 1] = radius * np.sin(np.radians(angle))
    return angle, poses


def _circle_linear_inputs(models) -> np.ndarray:
    return models["linear"].inverse(circle_poses()[1], check_limits=False)


def _circle(models, plant, fea_run) -> dict:
    angle, poses = circle_poses()
    stride = CIRCLE_STRIDE
    inputs = {"linear": _circle_linear_inputs(models), "nonlinear": plant.inverse(poses, check_limits=False)}
    tracks, errors, max_err, fea_tracks = {}, {}, {}, {}
    stresses = None
    for name, s in inputs.items():
        res = plant.solve_forward(s, check_limits=False)
        reached = res.poses
        if name == "nonlinear":
            stresses = res.extras["flexure_stress"]
        err = 1e3 * (reached[:, :2] - poses[:, :2])
        tracks[name] = reached[:, :2].tolist()
        errors[name] = {"x": err[:, 0].tolist(), "y": err[:, 1].tolist()}
        max_err[name] = {"x": float(np.abs(err[:, 0]).max()), "y": float(np.abs(err[:, 1]).max())}
        fea = fea_run("forward", s[::stride], True, f"circle, {name} inputs")
        if fea is not None:
            e = 1e3 * (fea["poses"][:, :2] - poses[::stride, :2])
            fea_tracks[name] = {"angle_deg": angle[::stride].tolist(), "x_um": e[:, 0].tolist(),
                                "y_um": e[:, 1].tolist(),
                                "max_error_um": {"x": float(np.abs(e[:, 0]).max()), "y": float(np.abs(e[:, 1]).max())}}
    return {
        "radius_mm": CIRCLE_RADIUS,
        "angle_deg": angle.tolist(),
        "commanded": poses[:, :2].tolist(),
        "inputs": {k: v.tolist() for k, v in inputs.items()},
        "reached": tracks,
        "error_um": errors,
        "max_error_um": max_err,
        "calculix_nlgeom": fea_tracks or None,
        "paper_max_error_um": paper.CIRCLE_MAX_ERROR_UM,
        "_stresses": {
            "angle_deg": angle.tolist(),
            "max_von_mises_MPa": stresses.tolist(),  # (points, leg, lower/upper)
            "peak_MPa": float(stresses.max()),
        },
    }


def _experiment(models, plant) -> list[dict]:
    """Figs. 13–16: what an interferometer on the commanded axis reads with each model's inputs."""
    out = []
    for item in paper.EXPERIMENT:
        pose = np.zeros(6)
        k = "xy".index(item["axis"])
        pose[k] = item["commanded"]
        readings = {}
        for name in ("linear", "linear_free_sliders", "rigid", "nonlinear_equilibrium"):
            s = models[name].inverse(pose, check_limits=False)
            readings[name] = float(plant.forward(s, check_limits=False)[k])
        out.append({"axis": item["axis"], "commanded": item["commanded"], "paper_measured": item["measured"],
                    "readings_mm": readings,
                    "paper_error_um": 1e3 * (item["measured"] - item["commanded"]),
                    "error_um": {n: 1e3 * (v - item["commanded"]) for n, v in readings.items()}})
    return out
