"""Power coupling between two Gaussian modes: lateral offset, tilt and axial gap.

The coupling efficiency is the normalised overlap integral of the source mode, propagated
across the gap, with the target mode (Marcuse 1977; Joyce & DeLoach 1984)::

    η = |∫ E_s E_t* dA|² / (∫ |E_s|² dA · ∫ |E_t|² dA)

Both modes are circular Gaussians with their waists at their own facets (a fibre end, an
edge-coupler facet).  In the paraxial approximation the integral separates into one
factor per transverse axis, each in closed form (see :func:`axis_efficiency`).

Units: mode-field diameters, wavelength, offsets and gaps in **µm** (the photonics
convention of the datasheets these numbers come from); tilts in **rad**;
:meth:`GaussianCoupling.efficiency_at` takes a pose in the package's convention
(mm and degrees, docs/conventions.md).

References
----------
D. Marcuse, "Loss analysis of single-mode fiber splices," Bell Syst. Tech. J. 56 (5),
703–718 (1977).
W. B. Joyce and B. C. DeLoach, "Alignment of Gaussian beams," Appl. Opt. 23 (23),
4187–4196 (1984).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..transforms import rotation_matrix

__all__ = ["GaussianCoupling", "axis_efficiency", "to_db"]

#: SMF-28-like single-mode fibre at 1550 nm: mode-field diameter, µm.
SMF28_MFD = 10.4
#: A silicon-photonics edge coupler (inverse taper): mode-field diameter, µm.
EDGE_COUPLER_MFD = 3.0
#: Telecom C band, µm.
C_BAND_WAVELENGTH = 1.55


def axis_efficiency(w_source, w_target, k, gap, offset, tilt):
    """One transverse axis' factor of the Gaussian overlap integral (closed form).

    The source field ``exp(-a x²)`` with ``a = i k / (2 q)``, ``q = gap + i z_R``,
    ``z_R = k w_s² / 2`` (its waist propagated over ``gap``), against the target field
    ``exp(-(x - d)² / w_t²) · exp(-i k θ x)`` (waist at the target facet, centred at the
    offset ``d``, its axis tilted by ``θ`` towards +x; phases in the ``exp(-i k z)``
    convention of the source field, whose wavefront term is ``exp(-i k x² / 2R)``)::

        η_axis = 2 √(Re a · b) / |a + b| · exp(2 Re[(2 b d + i k θ)² / (4 (a + b))] − 2 b d²),

    with ``b = 1 / w_t²``.  The product of the x and y factors is the efficiency.

    Parameters
    ----------
    w_source, w_target : float
        Mode-field radii (1/e² intensity), µm.
    k : float
        Wavenumber in the gap medium, 2π n / λ, 1/µm.
    gap, offset : array_like
        Axial distance between the facets and lateral offset of the target, µm (broadcast).
    tilt : array_like
        Angle of the target axis to the source axis in this axis' plane, rad.

    Returns
    -------
    ndarray
        Efficiency factor in (0, 1].
    """
    gap = np.asarray(gap, dtype=float)
    offset = np.asarray(offset, dtype=float)
    tilt = np.asarray(tilt, dtype=float)
    z_r = 0.5 * k * w_source**2
    a = 1j * k / (2.0 * (gap + 1j * z_r))
    b = 1.0 / w_target**2
    s = a + b
    prefactor = 2.0 * np.sqrt(a.real * b) / np.abs(s)
    exponent = 2.0 * ((2.0 * b * offset + 1j * k * tilt) ** 2 / (4.0 * s)).real - 2.0 * b * offset**2
    return prefactor * np.exp(exponent)


def to_db(efficiency):
    """Coupling loss in dB (positive), ``-10 log10 η``."""
    return -10.0 * np.log10(np.asarray(efficiency, dtype=float))


@dataclass(frozen=True)
class GaussianCoupling:
    """Power coupling efficiency of two circular Gaussian modes.

    Parameters
    ----------
    mode_field_diameter_source : float
        Mode-field diameter (1/e² intensity) of the source, e.g. the fibre, µm.
        Default 10.4 µm (SMF-28 at 1550 nm).
    mode_field_diameter_target : float
        Mode-field diameter of the target, e.g. a waveguide's edge coupler, µm. Default 3 µm.
    wavelength : float
        Vacuum wavelength, µm. Default 1.55 µm.
    gap : float
        Axial distance between the facets at the aligned pose, µm (keyword only, ≥ 0).
    refractive_index : float
        Index of the medium in the gap (1 for air, ≈ 1.45–1.5 for index-matching gel).

    Notes
    -----
    Paraxial, small-angle result: valid while the tilt is well below the divergence
    half-angle of the modes (λ / (π n w) ≈ 0.1–0.3 rad here) and ignores Fresnel
    reflection at the facets (a constant factor that does not move the optimum).
    """

    mode_field_diameter_source: float = SMF28_MFD
    mode_field_diameter_target: float = EDGE_COUPLER_MFD
    wavelength: float = C_BAND_WAVELENGTH
    gap: float = 0.0
    refractive_index: float = 1.0

    def __post_init__(self):
        for name in ("mode_field_diameter_source", "mode_field_diameter_target", "wavelength", "refractive_index"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"GaussianCoupling: {name} must be a positive number, got {value!r}")
        if not (isinstance(self.gap, (int, float)) and math.isfinite(self.gap) and self.gap >= 0):
            raise ConfigError(f"GaussianCoupling: gap must be >= 0 µm, got {self.gap!r}")

    @property
    def waists(self) -> tuple[float, float]:
        """Mode-field radii (source, target), µm."""
        return 0.5 * self.mode_field_diameter_source, 0.5 * self.mode_field_diameter_target

    @property
    def wavenumber(self) -> float:
        """k = 2π n / λ in the gap medium, 1/µm."""
        return 2.0 * math.pi * self.refractive_index / self.wavelength

    def efficiency(self, offset=(0.0, 0.0), tilt=(0.0, 0.0), gap=None) -> np.ndarray:
        """Coupling efficiency for a misalignment of the target relative to the source.

        Parameters
        ----------
        offset : array_like, shape (..., 2)
            Lateral offset (x, y) of the target's axis from the source's, µm.
        tilt : array_like, shape (..., 2)
            Angle of the target's axis to the source's axis in the x–z and the y–z plane, rad.
        gap : array_like, shape (...), optional
            Axial distance between the facets, µm (default: :attr:`gap`).

        Returns
        -------
        ndarray, shape (...)
            Power coupling efficiency in (0, 1].
        """
        offset = np.asarray(offset, dtype=float)
        tilt = np.asarray(tilt, dtype=float)
        if offset.shape[-1:] != (2,) or tilt.shape[-1:] != (2,):
            raise ConfigError(f"offset and tilt must have shape (..., 2), got {offset.shape} and {tilt.shape}")
        gap = self.gap if gap is None else np.asarray(gap, dtype=float)
        if np.any(np.asarray(gap) < 0):
            raise ConfigError("the gap between the facets must be >= 0 µm (the facets would overlap)")
        w_s, w_t = self.waists
        k = self.wavenumber
        return axis_efficiency(w_s, w_t, k, gap, offset[..., 0], tilt[..., 0]) * axis_efficiency(
            w_s, w_t, k, gap, offset[..., 1], tilt[..., 1]
        )

    def efficiency_at(self, pose) -> np.ndarray:
        """Coupling efficiency with the target at a pose relative to the aligned one.

        Parameters
        ----------
        pose : array_like, shape (..., 6)
            ``(x, y, z, rx, ry, rz)`` of the target facet in the source's frame (z along the
            optical axis, origin at the source's facet when aligned at the nominal gap), mm
            and degrees (fixed axes x → y → z, docs/conventions.md); ``z`` adds to the gap.

        Returns
        -------
        ndarray, shape (...)
        """
        return self.efficiency(*self.misalignment(pose))

    def misalignment(self, pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Offset (µm), tilt (rad) and gap (µm) of a relative pose, as :meth:`efficiency` takes them.

        Parameters
        ----------
        pose : array_like, shape (..., 6)
            As for :meth:`efficiency_at`, mm and degrees.

        Returns
        -------
        offset : ndarray, shape (..., 2)
        tilt : ndarray, shape (..., 2)
            Angles of the target's axis in the x–z and y–z planes.
        gap : ndarray, shape (...)
        """
        pose = np.asarray(pose, dtype=float)
        if pose.shape[-1:] != (6,):
            raise ConfigError(f"pose must have shape (..., 6), got {pose.shape}")
        axis = rotation_matrix(pose[..., 3:])[..., :, 2]
        tilt = np.stack([np.arctan2(axis[..., 0], axis[..., 2]), np.arctan2(axis[..., 1], axis[..., 2])], axis=-1)
        return 1e3 * pose[..., :2], tilt, self.gap + 1e3 * pose[..., 2]

    def best_offset(self, tilt, gap=None) -> np.ndarray:
        """Lateral offset of maximum coupling for a given tilt and gap, µm.

        Per axis the exponent of :func:`axis_efficiency` is quadratic in the offset ``d``;
        its maximum is at ``d* = k θ Im(u) / (2 (b Re(u) − 1))`` with ``u = 1 / (a + b)``, which
        equals ``θ · gap · w_t² / (w_s² + w_t²)`` (16.8 nm at 0.5° and 25 µm for SMF-28 on a 3 µm
        coupler: far less than the ray picture's θ · gap).  Tested against a numerical maximisation
        of the overlap integral by quadrature (tests/test_align_coupling.py) to 0.02 nm.

        Parameters
        ----------
        tilt : array_like, shape (..., 2)
            rad.
        gap : array_like, shape (...), optional
            µm (default :attr:`gap`).

        Returns
        -------
        ndarray, shape (..., 2)
        """
        tilt = np.asarray(tilt, dtype=float)
        gap = self.gap if gap is None else np.asarray(gap, dtype=float)
        w_s, w_t = self.waists
        k = self.wavenumber
        a = 1j * k / (2.0 * (np.asarray(gap)[..., None] + 1j * 0.5 * k * w_s**2))
        b = 1.0 / w_t**2
        u = 1.0 / (a + b)
        return k * tilt * u.imag / (2.0 * (b * u.real - 1.0))

    @property
    def peak_efficiency(self) -> float:
        """Efficiency at zero offset and tilt, nominal gap (the mode-mismatch limit)."""
        return float(self.efficiency())

    def one_db_offset(self) -> float:
        """Lateral offset (one axis, µm) that costs 1 dB more than the peak, at the nominal gap.

        From the per-axis factor: the offset term is ``exp(-2 d² Re[a b / (a + b)])``.
        """
        w_s, w_t = self.waists
        k = self.wavenumber
        a = 1j * k / (2.0 * (self.gap + 1j * 0.5 * k * w_s**2))
        b = 1.0 / w_t**2
        curvature = (a * b / (a + b)).real
        return math.sqrt(math.log(10.0**0.1) / (2.0 * curvature))
