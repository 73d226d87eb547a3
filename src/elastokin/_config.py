"""Checks shared by the platform-file readers: keys, numbers, vectors; TOML strings and numbers."""

from __future__ import annotations

import json
import math

from .errors import ConfigError


def _check_keys(table, allowed, ctx, where):
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ConfigError(
            f"{where}: unknown key {unknown[0]!r} in {ctx}; allowed keys are: {', '.join(sorted(allowed))}"
        )


def _require(table, key, ctx, where):
    if key not in table:
        raise ConfigError(f"{where}: missing key {key!r} in {ctx}")
    return table[key]


def _number(value, ctx, where) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where}: {ctx} must be a finite number, got {value!r}")
    return float(value)


def _positive(value, ctx, where) -> float:
    x = _number(value, ctx, where)
    if not x > 0:
        raise ConfigError(f"{where}: {ctx} must be positive, got {x}")
    return x


def _vector(value, n, ctx, where) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != n:
        raise ConfigError(f"{where}: {ctx} must be a list of {n} numbers, got {value!r}")
    return tuple(_number(v, ctx, where) for v in value)


def _toml_string(text: str) -> str:
    """A TOML basic string (JSON string escapes are valid TOML)."""
    return json.dumps(text, ensure_ascii=False)


def _num(x) -> str:
    """repr of a Python float reads back bit-identical (a NumPy scalar's repr is not TOML)."""
    return repr(float(x))


def _vec(v) -> str:
    return "[" + ", ".join(_num(x) for x in v) + "]"
