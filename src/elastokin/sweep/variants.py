"""As-built variants of a platform: tolerances (σ per error kind and leg) and their seeded draws.

A variant is the design with manufacturing errors drawn by
:func:`elastokin.manufacturing.manufacturing_errors` (uniform errors, the same routine as
:func:`~elastokin.manufacturing.as_built_platform`), scaled so that each error has the standard
deviation σ the :class:`Tolerances` give (half-width ``√3·σ``).  Variant ``k`` of a sweep
draws from the ``k``-th child of ``numpy.random.SeedSequence(seed).spawn(samples)``, so a
variant's errors depend only on ``(seed, k)`` — never on chunking or scheduling.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..manufacturing import apply_manufacturing_errors, manufacturing_errors
from ..errors import ConfigError
from ..platform import Platform

#: Error kinds, the unit of their σ, and the deviation coordinates each has per leg.
KINDS = {
    "joint": ("mm", ("base_x", "base_y", "base_z", "top_x", "top_y", "top_z")),
    "rail": ("deg", ("tilt_a", "tilt_b")),
    "length": ("mm", ("rod",)),
    "diameter": ("relative", ("lower", "upper")),
}


@dataclass(frozen=True)
class Tolerances:
    """Standard deviations of the manufacturing errors, one for all legs or six (legs 1–6).

    Parameters
    ----------
    joint : float or tuple of 6 float
        σ of each coordinate of each base and platform joint, mm (default 0.010).
    rail : float or tuple of 6 float
        σ of each of the two tilts of a slider rail towards the x and y axes of
        ``frame_along(direction)`` (:mod:`elastokin.manufacturing`'s convention), degrees
        (default 0.02° ≈ 0.35 mrad).
    length : float or tuple of 6 float
        σ of each rod's length error, mm (default 0.010).
    diameter : float or tuple of 6 float
        σ of each flexure's relative diameter error (default 0.004 = 0.4 %).
    """

    joint: float | tuple = 0.010
    rail: float | tuple = 0.02
    length: float | tuple = 0.010
    diameter: float | tuple = 0.004

    def __post_init__(self):
        for kind in KINDS:
            value = getattr(self, kind)
            try:
                a = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                a = np.full(1, np.nan)
            if a.shape not in ((), (6,)) or not (np.isfinite(a).all() and np.all(a >= 0)):
                raise ConfigError(f"tolerance {kind!r} must be a σ >= 0 or 6 of them (legs 1-6), got {value!r}")
            object.__setattr__(self, kind, float(a) if a.ndim == 0 else tuple(float(x) for x in a))

    def sigma(self, kind: str) -> np.ndarray:
        """σ per leg of one error kind, shape (6,), in the kind's unit (:data:`KINDS`)."""
        return np.broadcast_to(np.asarray(getattr(self, kind), dtype=float), (6,))

    def as_dict(self) -> dict:
        return asdict(self)


def parameter_names() -> list[str]:
    """Names of the tolerance parameters the sensitivity ranks: ``"rail[3]"`` = leg 3's rail."""
    return [f"{kind}[{leg}]" for kind in KINDS for leg in range(1, 7)]


def deviation_columns() -> list[tuple[str, str]]:
    """``(column, parameter)`` of the 66 deviation coordinates, in :func:`draw` order."""
    return [
        (f"{kind}_{leg}_{coord}_{unit}", f"{kind}[{leg}]")
        for kind, (unit, coords) in KINDS.items()
        for leg in range(1, 7)
        for coord in coords
    ]


def variant_seeds(seed, samples: int) -> list[np.random.SeedSequence]:
    """One independent seed per variant: ``SeedSequence(seed).spawn(samples)``."""
    return np.random.SeedSequence(seed).spawn(samples)


def draw(platform: Platform, tolerances: Tolerances, seed) -> tuple[Platform, np.ndarray, np.ndarray]:
    """One as-built variant and its deviations.

    Parameters
    ----------
    platform : Platform
    tolerances : Tolerances
    seed : numpy.random.SeedSequence or int

    Returns
    -------
    variant : Platform
    slider_offset : ndarray, shape (6,)
        mm, added to the commanded slider inputs on ``variant`` (rod length errors; see
        :func:`~elastokin.manufacturing.apply_manufacturing_errors`).
    deviations : ndarray, shape (66,)
        The drawn errors in :func:`deviation_columns` order (mm, degrees, relative).
    """
    root3 = math.sqrt(3.0)
    errors = manufacturing_errors(
        platform,
        joint=root3 * tolerances.sigma("joint"),
        rail=np.radians(root3 * tolerances.sigma("rail")),
        diameter=root3 * tolerances.sigma("diameter"),
        length=root3 * tolerances.sigma("length"),
        seed=seed,
    )
    deviations = np.concatenate(
        [
            np.hstack([errors["base_joint"], errors["platform_joint"]]).ravel(),
            np.degrees(errors["rail"]).ravel(),
            errors["length"].ravel(),
            errors["diameter"].ravel(),
        ]
    )
    variant, slider_offset = apply_manufacturing_errors(platform, errors, label="sweep variant")
    return variant, slider_offset, deviations
