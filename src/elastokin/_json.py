"""JSON output of NumPy results (the CLI's ``--json`` and the reproduction's ``results.json``)."""

import numpy as np


def json_default(x):
    """``json.dumps(..., default=json_default)``: arrays as lists, NumPy scalars as numbers."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"{type(x).__name__} is not JSON serialisable")
