"""Calibration: identify the as-built platform from measured poses (docs/calibration.md).

::

    import elastokin as ek
    data = ek.read_measurements("measurements.csv")            # s1..s6 + any of x..rz
    cal = ek.calibrate(ek.load_platform("hou-6pss"), data, parameters="geometry+stiffness")
    cal.residuals_after.rms, cal.unidentifiable, cal.platform.to_toml()

Seeded as-built platforms (the simulated machines of the tests and the experiment) come from the
project's one generator, :func:`elastokin.manufacturing.as_built_platform`.
"""

import importlib

from .measurements import Measurements, read_measurements
from .poses import CalibrationPlan, calibration_poses
from .parameters import PARAMETER_SETS, Parametrisation, instrument_reading
from .result import CalibrationResult, ParameterEstimate, Residuals

__all__ = [
    "Measurements",
    "read_measurements",
    "calibrate",
    "CalibrationResult",
    "ParameterEstimate",
    "Residuals",
    "calibration_poses",
    "CalibrationPlan",
    "Parametrisation",
    "instrument_reading",
    "LOSSES",
    "PARAMETER_SETS",
]

#: The fit (SciPy's optimiser, ≈ 0.4 s of import) loads on first use: ``calibrate plan`` and
#: every refusal of bad input start without it.
_LAZY = {"calibrate": ".fit", "LOSSES": ".fit"}


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
