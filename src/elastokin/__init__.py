"""elastokin — elastokinematics of compliant parallel positioning platforms.

Quick start::

    import elastokin as ek
    platform = ek.load_platform("hou-6pss")        # or a path to a .toml
    model = ek.LinearModel(platform)               # or ek.RigidModel(platform)
    s = model.inverse([6, 0, 0, 0, 0, 0])          # pose (mm, deg) -> actuators (mm)
    q = model.forward(s)                           # actuators (mm) -> pose (mm, deg)

Conventions: ``docs/conventions.md``.
"""

from .calibration import CalibrationResult, Measurements, calibrate, calibration_poses, read_measurements
from .errors import (
    ConfigError,
    ConvergenceError,
    ElastokinError,
    LimitError,
    SolverError,
    UnreachablePoseError,
)
from .models import (
    FKResult, IKResult, KinematicModel, LinearModel, NonlinearModel, PlatformStiffness, RigidModel, Tracker,
)
from .motion import (
    CheckResult,
    Frames,
    MotionLimits,
    Trajectory,
    Transform,
    Travel,
    Workspace,
    arc,
    check,
    circle,
    line,
    max_travel,
    plan,
    raster,
    read_trajectory_csv,
    spiral,
    time_parametrize,
    waypoints,
)
from .motion.workspace import workspace
from .platform import (
    DEFAULT_PLATFORM,
    Leg,
    Material,
    Platform,
    Segment,
    builtin_platforms,
    load_platform,
    platform_from_dict,
)

__version__ = "0.1.0"

MODELS = {cls.name: cls for cls in (RigidModel, LinearModel, NonlinearModel)}

__all__ = [
    "ConfigError", "ConvergenceError", "ElastokinError", "LimitError", "SolverError",
    "UnreachablePoseError", "FKResult", "IKResult", "KinematicModel", "LinearModel", "NonlinearModel",
    "PlatformStiffness", "RigidModel", "Tracker", "DEFAULT_PLATFORM", "Leg", "Material", "Platform",
    "Segment", "builtin_platforms", "load_platform", "platform_from_dict", "MODELS",
    "CheckResult", "Frames", "MotionLimits", "Trajectory", "Transform", "Travel", "Workspace",
    "arc", "check", "circle", "line", "max_travel", "plan", "raster", "read_trajectory_csv", "spiral",
    "time_parametrize", "waypoints", "workspace",
    "CalibrationResult", "Measurements", "calibrate", "calibration_poses", "read_measurements",
]


def __getattr__(name):
    # ``ek.fea`` is imported on first use (it is heavier and optional).
    if name == "fea":
        import importlib

        return importlib.import_module("elastokin.fea")
    raise AttributeError(f"module 'elastokin' has no attribute {name!r}")
