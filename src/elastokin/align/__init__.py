"""Photonic alignment on the compliant platform: coupling model (more to come: issue 15).

* :class:`GaussianCoupling` — power coupling of two Gaussian modes versus lateral offset,
  tilt and axial gap (the overlap integral in closed form).
"""

from .coupling import GaussianCoupling, axis_efficiency, to_db

__all__ = ["GaussianCoupling", "axis_efficiency", "to_db"]
