"""Status codes of the numba kernels, the statuses they stand for, and the singularity thresholds.

The kernels report one integer per pose; :func:`status_from_codes` is the one place where
those become the result's :class:`~elastokin.models.Status` members (``"ok"``,
``"not-converged"``, ``"singular"``, ``"unreachable"``).
"""

from __future__ import annotations

import numpy as np

from .base import Status

#: Kernel status codes (int64 in the kernels' output arrays).
OK, NOT_CONVERGED, SINGULAR, UNREACHABLE = 0, 1, 2, 3
#: Result status string of each code.
STATUS_NAMES = {OK: "ok", NOT_CONVERGED: "not-converged", SINGULAR: "singular", UNREACHABLE: "unreachable"}

#: Singularity test of the nonlinear model's LU factorisations (the 6×6 chain Jacobians
#: ∂g/∂(n, m0), the 7×7 free-slider blocks, the 6×6 platform systems): smallest pivot / largest
#: entry.  Their entries mix units (mm/N beside rad/(N·mm)), so the ratio depends on the
#: units and not only on the geometry; the test is set to flag only a factorisation that has
#: lost every digit: 1e-15 is ≈ 5 machine epsilons, below which the pivot is rounding noise.
SINGULAR_PIVOT_NONLINEAR = 1e-15
#: Singularity test of the rigid model's leg-closure Jacobian (rows: unit leg vectors and
#: their moment arms in mm, well scaled): a pivot ratio of 1e-10 is a condition number of
#: ≈ 1e10, where a 1e-10 mm closure tolerance no longer fixes the pose to a micrometre.
SINGULAR_PIVOT_RIGID = 1e-10


def status_from_codes(codes) -> np.ndarray:
    """Result statuses (:class:`~elastokin.models.Status` members, object array, same shape)
    for an array of kernel codes."""
    return _MEMBERS[np.asarray(codes)]


#: The Status member of each kernel code, indexed by code (a constant table).
_MEMBERS = np.empty(len(STATUS_NAMES), dtype=object)
_MEMBERS[:] = [Status(STATUS_NAMES[k]) for k in range(len(STATUS_NAMES))]
