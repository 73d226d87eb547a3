"""A seeded "as-built" platform: the drawing with random manufacturing errors.

The stand-in for a real machine in tests, the data-generating script and the report: its
measurements come from an FEA of this platform, never from the model being calibrated.
"""

from __future__ import annotations

from ..manufacturing import as_built_platform
from ..platform import Platform


def as_built(platform: Platform, seed, *, joints: float = 0.02, rails: float = 0.5, diameters: float = 0.4) -> Platform:
    """The platform with uniformly distributed manufacturing errors, home straight and unstressed.

    :func:`elastokin.manufacturing.as_built_platform` in the units of the calibration docs
    (mm, mrad, percent).

    Parameters
    ----------
    platform : Platform
        The drawing.
    seed : int or numpy.random.SeedSequence
        Seeds ``numpy.random.default_rng``.
    joints : float
        Each coordinate of every base and platform joint moves by up to ± this, mm.
    rails : float
        Each rail turns by up to ± this about each of the two axes across it, mrad.
    diameters : float
        Each flexure's diameter changes by up to ± this, percent.

    Returns
    -------
    Platform
        Named ``<name>-as-built``; every leg is straight at home (its rod takes the length
        change), P's home is the drawing's.
    """
    built = as_built_platform(platform, joint=joints, rail=rails * 1e-3, diameter=diameters / 100.0, seed=seed)
    return built.replace(name=f"{platform.name}-as-built",
                         description=f"{platform.name} with seeded manufacturing errors")
