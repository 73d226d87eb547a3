"""Imported once by the forkserver that local sweep clusters fork their workers from.

Not for user code.  :func:`elastokin.sweep.execution.local_cluster` starts a multiprocessing
forkserver with this module preloaded: it imports elastokin (numpy, scipy, numba) and loads
the nonlinear model's numba kernels from their on-disk cache, once, so that every worker forked
from the server starts with them in memory instead of importing and loading them itself
(≈ 1.3 s of CPU per worker on the 2-core development machine: issue 28).
"""

try:
    import numpy as np

    from ..models import NonlinearModel
    from ..platform import load_platform

    NonlinearModel(load_platform("hou-6pss")).solve_forward(np.zeros(6))
except Exception:  # noqa: BLE001 - a worker then loads what it needs itself, as a spawned one does
    pass
