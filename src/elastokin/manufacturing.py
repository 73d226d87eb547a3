"""As-built platforms: a design with seeded manufacturing errors, legs straight at home.

What a machine built to a drawing may be — joints displaced, rails tilted, flexure diameters
and rod lengths off — for the simulated machine (:mod:`elastokin.device`), the tolerance
sweeps (:mod:`elastokin.sweep`) and the calibration tests (:mod:`elastokin.calibration`).
Units: mm, rad, relative (diameters).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .errors import ConfigError
from .platform import Platform

__all__ = ["as_built_platform", "manufacturing_errors", "apply_manufacturing_errors"]


def as_built_platform(platform: Platform, *, joint=0.020, rail=0.5e-3, diameter=0.004, seed=None) -> Platform:
    """A platform with seeded manufacturing errors: what a machine built to ``platform`` may be.

    Parameters
    ----------
    platform : Platform
        The design.
    joint : float or array_like, shape (6,)
        Every coordinate of every base and platform joint is off by a uniform error in
        ``±joint``, mm (default 0.020 mm = ±20 µm); one bound for all legs or one per leg.
    rail : float or array_like, shape (6,)
        Every slider rail is tilted by uniform errors in ``±rail`` rad about two axes
        perpendicular to it (default ±0.5 mrad).
    diameter : float or array_like, shape (6,)
        Every flexure diameter is scaled by ``1 + e``, ``e`` uniform in ``±diameter``
        (default ±0.4 %).
    seed : int, numpy.random.SeedSequence or None

    Returns
    -------
    Platform
        Same home position; each rod's length makes its leg straight (unstressed) at home
        between the displaced joints.

    See Also
    --------
    manufacturing_errors, apply_manufacturing_errors : the draw and its application, separately
        (and rod length errors, which need a slider offset besides the platform).
    """
    errors = manufacturing_errors(platform, joint=joint, rail=rail, diameter=diameter, seed=seed)
    return apply_manufacturing_errors(platform, errors, label=f"seed {seed}")[0]


def manufacturing_errors(
    platform: Platform, *, joint=0.020, rail=0.5e-3, diameter=0.004, length=0.0, seed=None
) -> dict[str, np.ndarray]:
    """Draw the errors of :func:`as_built_platform` (same arguments, same random stream).

    ``length`` (float or shape (6,), default 0): bound of the uniform rod length errors, mm,
    drawn after all the others (so they do not change the other errors of a seed).

    Returns
    -------
    dict of str -> ndarray
        ``base_joint`` (6, 3) and ``platform_joint`` (6, 3) joint offsets, mm; ``rail`` (6, 2)
        tilts about the two axes perpendicular to each rail, rad; ``diameter`` (6, 2) relative
        diameter errors of the lower and upper flexure; ``length`` (6,) rod length errors, mm.
    """
    bounds = {
        name: _bound6(value, name)
        for name, value in (("joint", joint), ("rail", rail), ("diameter", diameter), ("length", length))
    }
    rng = np.random.default_rng(seed)
    errors = {
        "base_joint": np.empty((6, 3)),
        "platform_joint": np.empty((6, 3)),
        "rail": np.empty((6, 2)),
        "diameter": np.empty((6, 2)),
    }
    for i in range(len(platform.legs)):
        a = bounds["joint"][i]
        errors["base_joint"][i] = rng.uniform(-a, a, 3)
        errors["platform_joint"][i] = rng.uniform(-a, a, 3)
        a = bounds["rail"][i]
        errors["rail"][i] = rng.uniform(-a, a), rng.uniform(-a, a)
        a = bounds["diameter"][i]
        errors["diameter"][i] = rng.uniform(-a, a), rng.uniform(-a, a)
    errors["length"] = rng.uniform(-bounds["length"], bounds["length"])
    return errors


def apply_manufacturing_errors(platform: Platform, errors: dict, *, label: str = "") -> tuple[Platform, np.ndarray]:
    """The as-built platform for errors shaped as :func:`manufacturing_errors` returns them.

    Returns
    -------
    platform : Platform
        Straight legs at the same home: each rod as long as its displaced joints' span.
    slider_offset : ndarray, shape (6,)
        mm.  A rod longer by ``dl`` at unchanged joints cannot be straight at home; the returned
        platform moves that leg's base joint back along its rail by ``t`` (so
        ``|home + top - base + t·d| = span + dl``), and a slider reading ``s`` on the as-built
        machine is at ``s + slider_offset`` on the returned platform.  Zero without length errors.
    """
    legs, offsets = [], np.zeros(len(platform.legs))
    for i, leg in enumerate(platform.legs):
        base = np.array(leg.base_joint) + errors["base_joint"][i]
        top = np.array(leg.platform_joint) + errors["platform_joint"][i]
        d = np.array(leg.direction)
        e1 = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(d, e1)
        d = d + errors["rail"][i][0] * e1 + errors["rail"][i][1] * e2
        d /= np.linalg.norm(d)
        lower, upper = (
            dataclasses.replace(f, diameter=float(f.diameter * (1 + e)))
            for f, e in zip((leg.lower_flexure, leg.upper_flexure), errors["diameter"][i])
        )
        v = np.asarray(platform.home) + top - base
        span = float(np.linalg.norm(v)) + float(errors["length"][i])
        if errors["length"][i] != 0.0:
            vd = float(v @ d)
            if abs(vd) < 1e-6 * span:
                raise ConfigError(
                    f"leg {i + 1}'s rail is perpendicular to the leg: a rod length error cannot be "
                    "taken up along it; set the length error to 0"
                )
            # root of |v + t d| = span nearest 0, in the form that does not cancel
            offsets[i] = (span**2 - v @ v) / (vd + math.copysign(math.sqrt(vd**2 + span**2 - v @ v), vd))
            base = base - offsets[i] * d
        rod = dataclasses.replace(leg.rod, length=span - lower.length - upper.length)
        legs.append(
            dataclasses.replace(
                leg,
                base_joint=_floats(base),
                platform_joint=_floats(top),
                direction=_floats(d),
                lower_flexure=lower,
                rod=rod,
                upper_flexure=upper,
            )
        )
    source = f"{platform.source} as built ({label})" if label else f"{platform.source} as built"
    return platform.replace(legs=tuple(legs), source=source), offsets


def _bound6(value, name) -> np.ndarray:
    a = np.broadcast_to(np.asarray(value, dtype=float), (6,))
    if not (np.all(a >= 0) and np.isfinite(a).all()):
        raise ConfigError(f"{name} must be a number >= 0 or 6 of them (one per leg), got {value!r}")
    return a


def _floats(v) -> tuple:
    return tuple(float(x) for x in v)
