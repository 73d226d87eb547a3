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


def positive(x, name, allow_inf=False) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a positive number, got {x!r}") from None
    if not (v > 0 and (allow_inf or math.isfinite(v))):
        raise ConfigError(f"{name} must be a positive number, got {x!r}")
    return v
