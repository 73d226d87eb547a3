"""A seeded "as-built" platform: the drawing with random manufacturing errors.

The stand-in for a real machine in tests, the data-generating script and the report: its
measurements come from an FEA of this platform, never from the model being calibrated.
"""

from __future__ import annotations

import numpy as np

from ..platform import Platform
from .parameters import Parametrisation


def as_built(platform: Platform, seed, *, joints: float = 0.02, rails: float = 0.5, diameters: float = 0.4) -> Platform:
    """The platform with uniformly distributed manufacturing errors, home straight and unstressed.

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
    rng = np.random.default_rng(seed)
    par = Parametrisation.of(platform, "geometry+stiffness")
    values = par.nominal.copy()
    k = par.per_leg
    home = platform.home_position
    for i in range(6):
        v = values[i * k : (i + 1) * k]  # a view: base(3) rail(2) platform(3) length diameters(2)
        v[0:3] += rng.uniform(-joints, joints, 3)
        v[3:5] = np.degrees(rng.uniform(-rails, rails, 2) * 1e-3)
        v[5:8] += rng.uniform(-joints, joints, 3)
        v[8] = np.linalg.norm(home + v[5:8] - v[0:3])  # straight from the moved base joint
        v[9:11] *= 1.0 + rng.uniform(-diameters, diameters, 2) / 100.0
    return par.platform_of(values).replace(
        name=f"{platform.name}-as-built", description=f"{platform.name} with seeded manufacturing errors"
    )
