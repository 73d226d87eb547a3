"""Motion layer: command frames and pivot, trajectories, limit checks, workspace.

* :mod:`.frames` — :class:`Transform`, :class:`Frames` (work frame, tool frame, pivot).
* :mod:`.trajectory` — paths (:func:`line`, :func:`circle`, :func:`spiral`,
  :func:`raster`, :func:`waypoints`), :func:`time_parametrize`, :func:`plan`.
* :mod:`.limits` — :func:`check` and :class:`CheckResult`.
* :mod:`.workspace` — the function ``workspace`` (exported as ``elastokin.workspace``)
  and :func:`max_travel`.

Conventions and formulas: ``docs/motion.md``.
"""

from .frames import Frames, Transform
from .limits import CheckResult, Violation, check
from .trajectory import (
    MotionLimits,
    Path,
    TimedPath,
    Trajectory,
    TrajectoryTable,
    arc,
    circle,
    line,
    plan,
    raster,
    read_trajectory_csv,
    spiral,
    time_parametrize,
    waypoints,
)
from .workspace import Travel, Workspace, max_travel

__all__ = [
    "Frames", "Transform", "CheckResult", "Violation", "check", "MotionLimits", "Path", "TimedPath",
    "Trajectory", "TrajectoryTable", "arc", "circle", "line", "plan", "raster", "read_trajectory_csv",
    "spiral", "time_parametrize", "waypoints", "Travel", "Workspace", "max_travel",
]
