"""The kernels' section table and the von Mises stress of a section (chain kernels, :mod:`._rod`).

The per-segment property table ``seg[c, j, SEG_*]`` is built from each segment's
:class:`~elastokin.sections.Section` by :func:`elastokin.models.nonlinear.state.segment_table`;
the kernels read only it (a new section kind changes that table, not the kernels).  The stress
kernels take the section forces of a state and the table's constants.
"""

from __future__ import annotations

import math

from numba import njit

from ._kernels import FASTMATH, kernel_only

#: Columns of the per-segment property table ``seg[c, j]`` (built from each segment's
#: :class:`~elastokin.sections.Section` by ``nonlinear.state.geometry``; a rigid segment has infinite
#: stiffnesses and zero compliances).  Isotropic variant (round sections): length (mm), EA (N),
#: EI (N·mm²), GJ (N·mm²), outer radius (mm, not read), κGA (N, the shear variant), and for the
#: stresses the area A (mm²), the section modulus W (mm³) and the area ``A_τ`` of the transverse
#: shear stress ``4V/(3A_τ)``.  The anisotropic variant (``Geometry.aniso``: a rectangle in the
#: platform) reads instead the bending compliance block ``C_b⁻¹`` and the shear compliance block
#: ``(κGA)⁻¹`` in the clamp frame's (d1, d2) (1/(N·mm²), 1/N), the principal axis 1 as
#: ``cos φ d1 + sin φ d2``, the section moduli W1, W2 and the torsion modulus W_t (mm³), and
#: SEG_ROUND = 1 for a round section (its bending stress |M_b|/W in any direction).
SEG_LENGTH, SEG_EA, SEG_EI, SEG_GJ, SEG_RADIUS, SEG_GA = 0, 1, 2, 3, 4, 5
SEG_AREA, SEG_W, SEG_TAU_AREA = 6, 7, 8
SEG_CB11, SEG_CB12, SEG_CB22, SEG_G11, SEG_G12, SEG_G22 = 9, 10, 11, 12, 13, 14
SEG_COS, SEG_SIN, SEG_W1, SEG_W2, SEG_WT, SEG_ROUND = 15, 16, 17, 18, 19, 20
N_SEG_PROPS = 21
#: Segments per chain in the kernels' arrays (a chain with fewer has 0 steps in the rest).
MAX_SEGMENTS = 8
#: Row of the state in the integrator's flat buffer (``_rod._ROW_Y``).
ROW_Y = 0


@njit(inline="always", fastmath=FASTMATH)
def _wrench_at(Y, c, lam, r0):
    """Force ``n`` (N) and moment ``m = m0 + n × (r − r0)`` (N·mm) of chain ``c`` about the
    section's centre ``r`` (base frame), from the costate ``lam`` = (n, m0 about ``r0``)."""
    ex = Y[0, c] - r0[0, c]
    ey = Y[1, c] - r0[1, c]
    ez = Y[2, c] - r0[2, c]
    n0, n1, n2 = lam[0, c], lam[1, c], lam[2, c]
    return n0, n1, n2, lam[3, c] + n1 * ez - n2 * ey, lam[4, c] + n2 * ex - n0 * ez, lam[5, c] + n0 * ey - n1 * ex


@njit(inline="always", fastmath=FASTMATH)
def _section_forces(Y, c, lam, r0):
    """Section forces of chain ``c`` at the state ``Y``: axial force ``N`` (N), torque ``T``,
    bending moment ``|M_b|`` (N·mm) and transverse shear force ``V = |n − N d3|`` (N).

    ``m = m0 + n × (r − r0)`` about ``r`` (module docstring), ``d3`` the section normal.
    """
    n0, n1, n2, mx, my, mz = _wrench_at(Y, c, lam, r0)
    d0, d1, d2 = Y[5, c], Y[8, c], Y[11, c]
    N = n0 * d0 + n1 * d1 + n2 * d2
    T = mx * d0 + my * d1 + mz * d2
    bx = mx - T * d0
    by = my - T * d1
    bz = mz - T * d2
    vx = n0 - N * d0
    vy = n1 - N * d1
    vz = n2 - N * d2
    return N, T, math.sqrt(bx * bx + by * by + bz * bz), math.sqrt(vx * vx + vy * vy + vz * vz)


@njit(cache=True, fastmath=FASTMATH, no_cfunc_wrapper=True)
def _von_mises(Y, c, lam, r0, area, section_modulus):
    """Max von Mises stress on the section surface of chain ``c`` at the state ``Y``, MPa.

    Axial ``N/A`` plus bending ``|M_b|/W`` at the outer fibre where they add, torsion
    ``τ = T/(2W)`` (``W_p = J/r = 2W`` for a solid circle): ``σ_vM = √(σ² + 3τ²)``.
    """
    N, T, Mb, _ = _section_forces(Y, c, lam, r0)
    sigma = abs(N) / area + Mb / section_modulus
    tau = abs(T) / (2.0 * section_modulus)
    return math.sqrt(sigma * sigma + 3.0 * tau * tau)


@njit(cache=True, fastmath=FASTMATH, no_cfunc_wrapper=True)
def _von_mises_shear(Y, c, lam, r0, area, section_modulus, tau_area):
    """Von Mises stress at the surface points of the bending neutral axis, with transverse shear, MPa.

    There the bending stress is zero and the transverse shear is largest: axial ``N/A``, and the
    shear of torsion ``T/(2W)`` plus the transverse shear ``4V/(3A)`` (``V = |n − N d3|``; the
    elementary (Jourawski) maximum for a solid circle; ``A_τ = tau_area``: the area, or for a tube
    the area that gives its maximum ``4V/(3A_τ)``) taken as adding — they are collinear at
    the surface point on the neutral axis when the shear force is normal to the bending moment
    (a cantilever), an upper bound otherwise: ``σ_vM = √((N/A)² + 3 (τ_T + τ_V)²)``.
    """
    N, T, _, V = _section_forces(Y, c, lam, r0)
    tau = abs(T) / (2.0 * section_modulus) + 4.0 * V / (3.0 * tau_area)
    sigma = abs(N) / area
    return math.sqrt(sigma * sigma + 3.0 * tau * tau)


@njit(cache=True, fastmath=FASTMATH, no_cfunc_wrapper=True)
def _von_mises_principal(Y, c, lam, r0, seg, j, shear):
    """Max von Mises stress of a section with two principal axes (a rectangle), chain ``c``, MPa.

    Outer fibre (the corner where all add): ``σ = |N|/A + |M1|/W1 + |M2|/W2``, torsion
    ``τ = |T|/W_t`` (``W_t = α w t²``), ``σ_vM = √(σ² + 3τ²)``; ``M1, M2`` the bending moment's
    components along the principal axes ``a1 = cos φ d1 + sin φ d2``, ``a2 = d3 × a1`` of the
    current section frame.  With ``shear = (True,)`` also the neutral-axis value with the
    transverse shear ``4V/(3A_τ)`` added to the torsion shear (as :func:`_von_mises_shear`), the
    larger of the two.
    """
    n0, n1, n2, mx, my, mz = _wrench_at(Y, c, lam, r0)
    co, si = seg[c, j, SEG_COS], seg[c, j, SEG_SIN]
    a0 = co * Y[3, c] + si * Y[4, c]
    a1 = co * Y[6, c] + si * Y[7, c]
    a2 = co * Y[9, c] + si * Y[10, c]
    b0 = -si * Y[3, c] + co * Y[4, c]
    b1 = -si * Y[6, c] + co * Y[7, c]
    b2 = -si * Y[9, c] + co * Y[10, c]
    d0, d1, d2 = Y[5, c], Y[8, c], Y[11, c]
    N = n0 * d0 + n1 * d1 + n2 * d2
    T = mx * d0 + my * d1 + mz * d2
    M1 = mx * a0 + my * a1 + mz * a2
    M2 = mx * b0 + my * b1 + mz * b2
    area = seg[c, j, SEG_AREA]
    if seg[c, j, SEG_ROUND] != 0.0:  # a round section beside rectangles: |M_b|/W in any direction
        bending = math.sqrt(M1 * M1 + M2 * M2) / seg[c, j, SEG_W1]
    else:
        bending = abs(M1) / seg[c, j, SEG_W1] + abs(M2) / seg[c, j, SEG_W2]
    sigma = abs(N) / area + bending
    tau = abs(T) / seg[c, j, SEG_WT]
    vm = math.sqrt(sigma * sigma + 3.0 * tau * tau)
    if len(shear) == 1:
        vx = n0 - N * d0
        vy = n1 - N * d1
        vz = n2 - N * d2
        tv = tau + 4.0 * math.sqrt(vx * vx + vy * vy + vz * vz) / (3.0 * seg[c, j, SEG_TAU_AREA])
        vm = max(vm, math.sqrt((N / area) ** 2 + 3.0 * tv * tv))
    return vm


@kernel_only()
def _track_stress(W, Y, L, P0, seg, j, stress, first, shear, aniso):
    """Fold the von Mises stress of the state in ``W`` (copied to ``Y``) into ``stress[:, j]``
    (with ``shear = (True,)`` the larger of the outer-fibre value and :func:`_von_mises_shear`'s;
    with ``aniso = (True,)`` :func:`_von_mises_principal`)."""
    lanes = Y.shape[1]
    for a in range(12):
        for c in range(lanes):
            Y[a, c] = W[(ROW_Y + a) * lanes + c]
    for c in range(lanes):
        if len(aniso) == 1:
            vm = _von_mises_principal(Y, c, L, P0, seg, j, shear)
        else:
            area, modulus = seg[c, j, SEG_AREA], seg[c, j, SEG_W]
            vm = _von_mises(Y, c, L, P0, area, modulus)
            if len(shear) == 1:
                vm = max(vm, _von_mises_shear(Y, c, L, P0, area, modulus, seg[c, j, SEG_TAU_AREA]))
        if first or vm > stress[c, j]:
            stress[c, j] = vm
