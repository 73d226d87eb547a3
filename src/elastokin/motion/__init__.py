"""Motion layer: command frames and pivot, trajectories, limit checks, workspace.

* :mod:`.frames` — :class:`Transform`, :class:`Frames` (work frame, tool frame, pivot).
* :mod:`.paths` — :func:`line`, :func:`circle`, :func:`arc`, :func:`spiral`, :func:`raster`,
  :func:`waypoints` (geometry only).
* :mod:`.timing` — :func:`time_parametrize` (trapezoidal segments on the servo grid).
* :mod:`.planning` — :func:`plan` and :class:`Trajectory` (checked setpoints).
* :mod:`.io` — the trajectory CSV (:func:`read_trajectory_csv`).
* :mod:`.limits` — :class:`MotionLimits`, :func:`check` and :class:`CheckResult`.
* :mod:`.workspace` — the function ``workspace`` (exported as ``elastokin.workspace``)
  and :func:`max_travel`.
* :mod:`.trajectory` — the names of paths, timing, planning and files in one namespace.

Conventions and formulas: ``docs/motion.md``.
"""

from .frames import Frames, Transform
from .io import TrajectoryTable, read_trajectory_csv
from .limits import CheckResult, MotionLimits, Violation, check
from .paths import Path, arc, circle, line, raster, spiral, waypoints
from .planning import Trajectory, plan
from .timing import TimedPath, time_parametrize
from .workspace import Travel, Workspace, max_travel

__all__ = [
    "Frames",
    "Transform",
    "CheckResult",
    "Violation",
    "check",
    "MotionLimits",
    "Path",
    "TimedPath",
    "Trajectory",
    "TrajectoryTable",
    "arc",
    "circle",
    "line",
    "plan",
    "raster",
    "read_trajectory_csv",
    "spiral",
    "time_parametrize",
    "waypoints",
    "Travel",
    "Workspace",
    "max_travel",
]
