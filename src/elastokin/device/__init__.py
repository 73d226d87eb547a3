"""Device layer: a simulated machine, the controller that drives it, and a GCS 2.0 TCP server.

* :mod:`.axes` — the :class:`Axes` protocol (six linear sliders) and the clocks.
* :mod:`.simulated` — :class:`SimulatedPlatform`: trapezoidal sliders, encoders, the true
  (as-built) platform, instruments (:meth:`~SimulatedPlatform.interferometer`,
  :meth:`~SimulatedPlatform.pose_sensor`).
* :mod:`.controller` — :class:`Controller`: poses in work/tool frames with a pivot, every
  limit checked before moving, setpoints streamed at the servo rate, half-closed loop.
* :mod:`.gcs` — the GCS 2.0 line protocol as pure code (bytes in, bytes out).
* :mod:`.gcs_commands` — what each GCS command does to a controller.
* :mod:`.server` — the TCP transport (``elastokin serve``).

Conventions and the command list: ``docs/device.md``.
"""

from .axes import Axes, SimulatedClock, WallClock
from .controller import Controller
from .simulated import (
    Instrument,
    SimulatedPlatform,
    apply_manufacturing_errors,
    as_built_platform,
    manufacturing_errors,
)

__all__ = [
    "Axes",
    "SimulatedClock",
    "WallClock",
    "Controller",
    "Instrument",
    "SimulatedPlatform",
    "as_built_platform",
    "manufacturing_errors",
    "apply_manufacturing_errors",
]
