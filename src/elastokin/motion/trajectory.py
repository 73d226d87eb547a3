"""Trajectories in three steps, each a module returning new immutable objects.

1. **Path** — pure geometry (:mod:`.paths`): :func:`line`, :func:`circle` / :func:`arc`,
   :func:`spiral`, :func:`raster`, :func:`waypoints`.
2. **Timing** — :func:`time_parametrize` (:mod:`.timing`): trapezoidal rest-to-rest segments
   on the servo grid within :class:`~elastokin.motion.limits.MotionLimits`.
3. **Setpoints** — :func:`plan` (:mod:`.planning`): every sample checked against every limit,
   then the actuator setpoints of a :class:`Trajectory`; files in :mod:`.io`.

This module gathers the names of the three steps in one place (``from
elastokin.motion.trajectory import plan, circle``); the code lives in the modules above.
"""

from .io import CSV_HEADER, TrajectoryTable, read_trajectory_csv, write_trajectory_csv
from .limits import MotionLimits
from .paths import Arc, Line, Path, Spiral, arc, circle, line, plane_axes, raster, spiral, waypoints
from .planning import Trajectory, plan
from .timing import DEFAULT_RATE, TimedPath, time_parametrize

__all__ = [
    "MotionLimits",
    "Line",
    "Arc",
    "Spiral",
    "Path",
    "TimedPath",
    "Trajectory",
    "TrajectoryTable",
    "line",
    "circle",
    "arc",
    "spiral",
    "raster",
    "waypoints",
    "plane_axes",
    "time_parametrize",
    "plan",
    "read_trajectory_csv",
    "write_trajectory_csv",
    "CSV_HEADER",
    "DEFAULT_RATE",
]
