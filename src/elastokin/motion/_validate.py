"""Argument checks shared by the motion modules (each raises ConfigError naming the argument)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError


def vector(x, n, name) -> tuple:
    a = np.asarray(x, dtype=float)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be {n} finite numbers, got {x!r}")
    return tuple(float(v) for v in a)


#: Smallest size (mm, deg, turns) and speed or acceleration (per s, per s²) the motion modules take:
#: far below any resolution of the platform; smaller values (down to subnormals) overflow the
#: timing's arithmetic.  The largest speed or acceleration limit that is not ``inf``.
SMALLEST, LARGEST_RATE = 1e-9, 1e12


def positive(x, name, allow_inf=False, smallest=SMALLEST, largest=math.inf) -> float:
    """A positive number within ``[smallest, largest]`` (``inf`` only with ``allow_inf``)."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a positive number, got {x!r}") from None
    if not (v > 0 and (allow_inf or math.isfinite(v))):
        raise ConfigError(f"{name} must be a positive number, got {x!r}")
    if not (smallest <= v <= largest or (allow_inf and v == math.inf)):
        raise ConfigError(f"{name} must be between {smallest:g} and {largest:g}, got {x!r}")
    return v
