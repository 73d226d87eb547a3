"""Beam sections and the cantilever compliance of eq. (2).

A leg is three straight prismatic bodies (lower flexure, rod, upper flexure),
each of solid circular cross-section.  Each body's compliance is the
cantilever compliance at its free (upper) end, clamped at its lower end, in a
frame with z along the body's axis from bottom to top.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CircularSection:
    """Solid circular cross-section.

    Parameters
    ----------
    diameter : float
        mm.
    """

    diameter: float

    @property
    def radius(self) -> float:
        """mm."""
        return 0.5 * self.diameter

    @property
    def area(self) -> float:
        """A = π r², mm²."""
        return np.pi * self.radius**2

    @property
    def second_moment(self) -> float:
        """I = π r⁴ / 4 about a diameter, mm⁴."""
        return np.pi * self.radius**4 / 4.0

    @property
    def polar_moment(self) -> float:
        """J = π r⁴ / 2, the torsion constant of a solid circle, mm⁴."""
        return np.pi * self.radius**4 / 2.0

    @property
    def section_modulus(self) -> float:
        """W = I / r, mm³ (bending stress = M / W)."""
        return self.second_moment / self.radius


def shear_coefficient(poisson_ratio) -> float:
    """Timoshenko shear coefficient κ of a solid circle: ``6 (1 + ν) / (7 + 6 ν)``.

    G. R. Cowper, "The shear coefficient in Timoshenko's beam theory", J. Appl. Mech. 33
    (1966) 335–340, Table 1 (solid circle); 0.886 for ν = 0.3.  The shear stiffness of a
    section is ``κ G A`` (N).

    Parameters
    ----------
    poisson_ratio : float
        ν, in (-1, 0.5).
    """
    nu = float(poisson_ratio)
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


def cantilever_compliance(length, section, youngs_modulus, shear_modulus):
    """Tip compliance of a clamped Euler–Bernoulli beam along z, eq. (2).

    ``d_tip = C @ F_tip`` with ``d = [dx, dy, dz, θx, θy, θz]`` (mm, rad) and
    ``F = [fx, fy, fz, mx, my, mz]`` (N, N·mm), both at the free end, in a frame
    with z along the beam from the clamp to the tip.  Shear deformation is not
    included (the paper's model).  It would add ``L/(κGA)`` to the lateral
    compliance ``L³/(3EI)``: ``3EI/(κGA L²) = 3·2(1+ν)/(16κ)·(d/L)²``, 0.33 % for
    the 13 mm × ⌀1 mm flexures (ν = 0.3, κ = 0.886, :func:`shear_coefficient`);
    1.3 % (4×) for a flexure clamped at both ends and displaced sideways (end
    rotations held, compliance ``L³/(12EI)``), as the flexures mostly deform in the
    platform.  ``NonlinearModel(shear=True)`` includes it (docs/nonlinear.md, "Shear").

    Parameters
    ----------
    length : float
        mm.
    section : CircularSection
    youngs_modulus, shear_modulus : float
        MPa (N/mm²).

    Returns
    -------
    ndarray, shape (6, 6)
        mm/N, 1/N, rad/(N·mm).
    """
    l, E, G = float(length), float(youngs_modulus), float(shear_modulus)
    EI = E * section.second_moment
    C = np.zeros((6, 6))
    C[0, 0] = C[1, 1] = l**3 / (3.0 * EI)
    C[2, 2] = l / (E * section.area)
    C[3, 3] = C[4, 4] = l / EI
    C[5, 5] = l / (G * section.polar_moment)
    C[0, 4] = C[4, 0] = l**2 / (2.0 * EI)
    C[1, 3] = C[3, 1] = -(l**2) / (2.0 * EI)
    return C
