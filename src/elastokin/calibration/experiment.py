"""The paper's Section V experiment, simulated on an as-built platform, before and after calibration.

Hou, Luo and Zhang drove their platform along x and read it with a laser interferometer: 1.6 µm
error at 1 mm, 19.8 µm at 6 mm, blamed on manufacturing and assembly.  Here the machine is a
seeded as-built platform whose errors are scaled so that the nominal model misses x = 6 mm by
19.8 µm; an interferometer reads x only (0.05 µm noise) at D-optimal poses for x-only data; the
platform is calibrated from those readings and driven along x again with the calibrated model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..platform import Platform
from .asbuilt import as_built
from .fit import calibrate
from .measurements import Measurements
from .poses import calibration_poses
from .result import CalibrationResult

#: The paper's measured x error at 6 mm (Section V), mm.
PAPER_ERROR_AT_6MM = 19.8e-3


@dataclass(frozen=True)
class PaperExperiment:
    """Numbers of :func:`paper_experiment`.

    Attributes
    ----------
    x : ndarray, shape (k,)
        Commanded x of P along the paper's path, mm.
    error_before, error_after : ndarray, shape (k,)
        |reached − commanded| in x with the nominal / calibrated model's inputs, mm.
    scale : float
        Factor on the default as-built tolerances (joints 20 µm, rails 0.5 mrad, diameters 0.4 %)
        that makes the nominal error at 6 mm equal the paper's 19.8 µm.
    calibration : CalibrationResult
    machine : str
        What played the machine (``"nonlinear"``: the rod model of the as-built platform;
        ``"opensees"``: its corotational FEA).
    """

    x: np.ndarray
    error_before: np.ndarray
    error_after: np.ndarray
    scale: float
    calibration: CalibrationResult
    machine: str


def paper_experiment(
    platform: Platform, *, seed: int = 13, measurements: int = 120, machine: str = "nonlinear", noise: float = 0.05e-3
) -> PaperExperiment:
    """Simulate the paper's x-axis interferometer experiment before and after calibration.

    Parameters
    ----------
    platform : Platform
        The drawing.
    seed : int
        Of the as-built errors and the noise.
    measurements : int
        x-only interferometer readings used for the calibration.
    machine : {"nonlinear", "opensees"}
        The stand-in for the real platform: the rod model or the OpenSees FEA (default mesh) of
        the as-built platform.
    noise : float
        Interferometer σ, mm.
    """
    from .. import fea
    from ..models import NonlinearModel

    def reach(truth, s):
        if machine == "opensees":
            return np.asarray(fea.forward(truth, s, solver="opensees", stresses=False, timeout=3600.0).poses)
        return NonlinearModel(truth).forward(s)

    nominal = NonlinearModel(platform)
    path = np.zeros((7, 6))
    path[:, 0] = np.arange(7.0)
    s_nominal = nominal.inverse(path)
    # errors grow linearly with the tolerances: one trial fixes the scale
    trial = as_built(platform, seed)
    scale = PAPER_ERROR_AT_6MM / abs(reach(trial, s_nominal[-1:])[0, 0] - 6.0)
    truth = as_built(platform, seed, joints=0.02 * scale, rails=0.5 * scale, diameters=0.4 * scale)
    plan = calibration_poses(platform, measurements, measured="x", within=(6.0, 3.0), seed=seed)
    rng = np.random.default_rng(seed)
    read = np.full((measurements, 6), np.nan)
    read[:, 0] = reach(truth, plan.actuators)[:, 0] + rng.normal(0.0, noise, measurements)
    cal = calibrate(
        platform, Measurements(plan.actuators, read, source="simulated interferometer"), sigma_translation=noise
    )
    before = np.abs(reach(truth, s_nominal)[:, 0] - path[:, 0])
    after = np.abs(reach(truth, NonlinearModel(cal.platform).inverse(path))[:, 0] - path[:, 0])
    return PaperExperiment(path[:, 0], before, after, float(scale), cal, machine)


def experiment_figure(result: PaperExperiment):
    """x error along the path before and after calibration (µm), as the paper's Fig. of Section V.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 3.5), layout="constrained")
    ax = fig.subplots()
    ax.plot(result.x, 1e3 * result.error_before, "o-", color="0.5", label="nominal model")
    ax.plot(result.x, 1e3 * result.error_after, "o-", color="C0", label="calibrated (x-only interferometer)")
    ax.plot([1.0, 6.0], [1.6, 19.8], "x", color="C3", ms=8, label="paper, measured")
    ax.set_xlabel("commanded x [mm]")
    ax.set_ylabel("|x error| [µm]")
    ax.set_title(f"as-built platform ({result.machine}), tolerances × {result.scale:.2g}")
    ax.legend(fontsize="small")
    return fig
