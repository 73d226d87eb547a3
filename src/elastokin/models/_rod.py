"""Kernel of the nonlinear model: one PSS chain as a geometrically exact Kirchhoff rod.

Mechanics (see ``docs/nonlinear.md``)
-------------------------------------
A chain is three straight prismatic segments (lower flexure, rod, upper flexure) in series,
arc length ``S`` measured in the reference (straight, unstressed) configuration from the lower
clamp.  The centreline ``r(S)`` (base frame, mm) and the section frame ``R(S)`` (columns
``d1, d2, d3``, ``d3`` the section normal) obey the extensible Kirchhoff (Euler–Bernoulli,
no shear) rod equations::

    r' = (1 + ε) d3,        ε = (n · d3) / EA                 (axial stretch)
    R' = R [κ]×,            κ = C⁻¹ Rᵀ m,  C = diag(EI, EI, GJ) (bending, torsion)
    n' = 0,                 m' = −r' × n                       (no load along the chain)

``n, m`` are the force (N) and moment about ``r(S)`` (N·mm) that the part of the chain above
``S`` exerts on the part below, in the base frame.  With no load along the chain ``n`` is
constant and the moment is algebraic in ``r``::

    m(S) = m0 + n × (r(S) − r0)

so the state integrated is only ``(r, R)`` (12 numbers) plus, for the tangent, the
variations ``(δr, δθ)`` (``δR = [δθ]× R``) with respect to the six base unknowns
``λ = (n, m0)``::

    δm  = δm0 + δn × (r − r0) + n × δr
    δr' = (δn·d3 + n·(δθ × d3)) / EA · d3 + (1 + ε) δθ × d3
    δθ' = R C⁻¹ Rᵀ (δm + m × δθ)

Discretisation: an explicit Runge–Kutta method (default Butcher's 6th order, or the classical
4th order) on ``(r, R, δr, δθ)`` with a fixed number
of equal steps per segment (the solution is smooth inside a segment and only its derivatives
jump at the segment ends, where a step always ends), so the error falls as ``h⁶`` (``h⁴``).
This module is the single source of truth for the chain mechanics; the platform solvers in
:mod:`elastokin.models.nonlinear` call it.

Layout of the state vector ``y`` (length ``N_STATE``): ``r`` at 0:3, ``R`` row-major at 3:12,
``δr`` for column k at ``12 + 3k``, ``δθ`` for column k at ``30 + 3k`` (k = 0..5: δn_x,
δn_y, δn_z, δm0_x, δm0_y, δm0_z).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._linalg import lu_factor, lu_solve  # noqa: F401  (re-exported for the solvers)

#: Columns of the per-segment property table ``seg[j]``.
SEG_LENGTH, SEG_EA, SEG_EI, SEG_GJ, SEG_RADIUS = 0, 1, 2, 3, 4
N_SEG_PROPS = 5
N_STATE = 48
OFF_DR = 12
OFF_DT = 30


@njit(cache=True, fastmath=False)
def _rhs(y, dy, n, m0, r0, EA, cb, ct, ncol):
    """Right-hand side of the rod ODE and of its variations (``ncol`` = 0 or 6 columns)."""
    ex = y[0] - r0[0]
    ey = y[1] - r0[1]
    ez = y[2] - r0[2]
    n0, n1, n2 = n[0], n[1], n[2]
    mx = m0[0] + n1 * ez - n2 * ey
    my = m0[1] + n2 * ex - n0 * ez
    mz = m0[2] + n0 * ey - n1 * ex
    R00, R01, R02 = y[3], y[4], y[5]
    R10, R11, R12 = y[6], y[7], y[8]
    R20, R21, R22 = y[9], y[10], y[11]
    # d3 = third column of R
    T = n0 * R02 + n1 * R12 + n2 * R22
    f = 1.0 + T / EA
    dy[0] = f * R02
    dy[1] = f * R12
    dy[2] = f * R22
    # kappa = C^-1 R^T m
    k0 = (R00 * mx + R10 * my + R20 * mz) * cb
    k1 = (R01 * mx + R11 * my + R21 * mz) * cb
    k2 = (R02 * mx + R12 * my + R22 * mz) * ct
    # R' = R [kappa]x
    dy[3] = R01 * k2 - R02 * k1
    dy[4] = R02 * k0 - R00 * k2
    dy[5] = R00 * k1 - R01 * k0
    dy[6] = R11 * k2 - R12 * k1
    dy[7] = R12 * k0 - R10 * k2
    dy[8] = R10 * k1 - R11 * k0
    dy[9] = R21 * k2 - R22 * k1
    dy[10] = R22 * k0 - R20 * k2
    dy[11] = R20 * k1 - R21 * k0
    for k in range(ncol):
        a = OFF_DR + 3 * k
        b = OFF_DT + 3 * k
        drx, dry, drz = y[a], y[a + 1], y[a + 2]
        dtx, dty, dtz = y[b], y[b + 1], y[b + 2]
        # dm = dm0 + dn x (r - r0) + n x dr
        dmx = n1 * drz - n2 * dry
        dmy = n2 * drx - n0 * drz
        dmz = n0 * dry - n1 * drx
        dT = 0.0
        if k == 0:
            dmy -= ez
            dmz += ey
            dT = R02
        elif k == 1:
            dmx += ez
            dmz -= ex
            dT = R12
        elif k == 2:
            dmx -= ey
            dmy += ex
            dT = R22
        elif k == 3:
            dmx += 1.0
        elif k == 4:
            dmy += 1.0
        else:
            dmz += 1.0
        # dd3 = dtheta x d3
        q0 = dty * R22 - dtz * R12
        q1 = dtz * R02 - dtx * R22
        q2 = dtx * R12 - dty * R02
        dT += n0 * q0 + n1 * q1 + n2 * q2
        g = dT / EA
        dy[a] = g * R02 + f * q0
        dy[a + 1] = g * R12 + f * q1
        dy[a + 2] = g * R22 + f * q2
        # w = dm + m x dtheta
        w0 = dmx + my * dtz - mz * dty
        w1 = dmy + mz * dtx - mx * dtz
        w2 = dmz + mx * dty - my * dtx
        v0 = (R00 * w0 + R10 * w1 + R20 * w2) * cb
        v1 = (R01 * w0 + R11 * w1 + R21 * w2) * cb
        v2 = (R02 * w0 + R12 * w1 + R22 * w2) * ct
        dy[b] = R00 * v0 + R01 * v1 + R02 * v2
        dy[b + 1] = R10 * v0 + R11 * v1 + R12 * v2
        dy[b + 2] = R20 * v0 + R21 * v1 + R22 * v2


@njit(cache=True)
def _von_mises(y, n, m0, r0, area, section_modulus):
    """Max von Mises stress on the section surface at the state ``y``, MPa.

    Axial ``N/A`` plus bending ``|M_b|/W`` at the outer fibre where they add, torsion
    ``τ = T/(2W)`` (``W_p = J/r = 2W`` for a solid circle): ``σ_vM = √(σ² + 3τ²)``.
    """
    ex = y[0] - r0[0]
    ey = y[1] - r0[1]
    ez = y[2] - r0[2]
    mx = m0[0] + n[1] * ez - n[2] * ey
    my = m0[1] + n[2] * ex - n[0] * ez
    mz = m0[2] + n[0] * ey - n[1] * ex
    d0, d1, d2 = y[5], y[8], y[11]
    N = n[0] * d0 + n[1] * d1 + n[2] * d2
    T = mx * d0 + my * d1 + mz * d2
    bx = mx - T * d0
    by = my - T * d1
    bz = mz - T * d2
    Mb = math.sqrt(bx * bx + by * by + bz * bz)
    sigma = abs(N) / area + Mb / section_modulus
    tau = abs(T) / (2.0 * section_modulus)
    return math.sqrt(sigma * sigma + 3.0 * tau * tau)


#: Explicit Runge–Kutta tableaux ``(A, b)`` (the ODE is autonomous, so ``c`` is not needed).
#: "rk4": the classical 4th-order method.  "rk6": Butcher's 7-stage 6th-order method
#: (J. C. Butcher, J. Austral. Math. Soc. 4 (1964) 179–194), the default.
TABLEAUX = {
    "rk4": (
        np.array([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1.0, 0]]),
        np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]),
    ),
    "rk6": (
        np.array([
            [0, 0, 0, 0, 0, 0, 0],
            [1 / 3, 0, 0, 0, 0, 0, 0],
            [0, 2 / 3, 0, 0, 0, 0, 0],
            [1 / 12, 1 / 3, -1 / 12, 0, 0, 0, 0],
            [-1 / 16, 9 / 8, -3 / 16, -3 / 8, 0, 0, 0],
            [0, 9 / 8, -3 / 8, -3 / 4, 1 / 2, 0, 0],
            [9 / 44, -9 / 11, 63 / 44, 18 / 11, 0, -16 / 11, 0],
        ]),
        np.array([11 / 120, 0, 27 / 40, 27 / 40, -4 / 15, -4 / 15, 11 / 120]),
    ),
}
#: Order of accuracy of each tableau.
ORDERS = {"rk4": 4, "rk6": 6}


@njit(cache=True)
def integrate_chain(r0, R0, n, m0, seg, steps, ncol, y, work, stress, rkA, rkb, want_stress=False):
    """Integrate one chain from its lower clamp to its upper end.

    Parameters
    ----------
    r0 : ndarray, shape (3,)
        Lower clamp position (slider at ``s``), base frame, mm.
    R0 : ndarray, shape (3, 3)
        Lower clamp section frame (``d3`` along the home leg axis).
    n, m0 : ndarray, shape (3,)
        Chain force (N) and moment at the lower clamp (N·mm), base frame.
    seg : ndarray, shape (3, N_SEG_PROPS)
        Per segment: length (mm), EA (N), EI (N·mm²), GJ (N·mm²), radius (mm).
    steps : ndarray of int, shape (3,)
        Runge–Kutta steps per segment (equal steps; a step always ends at a segment end).
    ncol : int
        0 (state only) or 6 (state and the variations w.r.t. ``(n, m0)``).
    y : ndarray, shape (N_STATE,)
        Output: state at the upper end (see module docstring).
    work : ndarray, shape (8, N_STATE)
        Scratch.
    stress : ndarray, shape (2,)
        Output: max von Mises stress (MPa) over the step nodes of the lower and upper flexures.
    rkA, rkb : ndarray
        Butcher tableau (see ``TABLEAUX``); the steps are coded with these coefficients as
        literals (``_step_rk6``, ``_step_rk4``), selected by the number of stages.
    want_stress : bool
        Track the flexure stresses (off inside Newton iterations).
    """
    nst = 12 + 6 * ncol
    ns = rkb.shape[0]
    for a in range(N_STATE):
        y[a] = 0.0
    y[0] = r0[0]
    y[1] = r0[1]
    y[2] = r0[2]
    for a in range(3):
        for b in range(3):
            y[3 + 3 * a + b] = R0[a, b]
    stress[0] = 0.0
    stress[1] = 0.0
    for j in range(3):
        L = seg[j, SEG_LENGTH]
        EA = seg[j, SEG_EA]
        cb = 1.0 / seg[j, SEG_EI]
        ct = 1.0 / seg[j, SEG_GJ]
        rad = seg[j, SEG_RADIUS]
        area = math.pi * rad * rad
        W = math.pi * rad * rad * rad / 4.0
        sidx = -1
        if j == 0:
            sidx = 0
        elif j == 2:
            sidx = 1
        if sidx >= 0 and want_stress:
            vm = _von_mises(y, n, m0, r0, area, W)
            if vm > stress[sidx]:
                stress[sidx] = vm
        nsteps = steps[j]
        h = L / nsteps
        for _ in range(nsteps):
            if ns == 7:
                _step_rk6(y, h, work, nst, n, m0, r0, EA, cb, ct, ncol)
            else:
                _step_rk4(y, h, work, nst, n, m0, r0, EA, cb, ct, ncol)
            if sidx >= 0 and want_stress:
                vm = _von_mises(y, n, m0, r0, area, W)
                if vm > stress[sidx]:
                    stress[sidx] = vm


@njit(cache=True)
def _step_rk4(y, h, K, nst, n, m0, r0, EA, cb, ct, ncol):
    """One classical RK4 step (coefficients as literals, the ``"rk4"`` tableau)."""
    yt = K[7]
    _rhs(y, K[0], n, m0, r0, EA, cb, ct, ncol)
    for a in range(nst):
        yt[a] = y[a] + 0.5 * h * K[0, a]
    _rhs(yt, K[1], n, m0, r0, EA, cb, ct, ncol)
    for a in range(nst):
        yt[a] = y[a] + 0.5 * h * K[1, a]
    _rhs(yt, K[2], n, m0, r0, EA, cb, ct, ncol)
    for a in range(nst):
        yt[a] = y[a] + h * K[2, a]
    _rhs(yt, K[3], n, m0, r0, EA, cb, ct, ncol)
    for a in range(nst):
        y[a] += h / 6.0 * (K[0, a] + 2.0 * (K[1, a] + K[2, a]) + K[3, a])


@njit(cache=True)
def _step_rk6(y, h, K, nst, n, m0, r0, EA, cb, ct, ncol):
    """One step of Butcher's 7-stage 6th-order method (the ``"rk6"`` tableau, as literals)."""
    yt = K[7]
    _rhs(y, K[0], n, m0, r0, EA, cb, ct, ncol)
    for a in range(nst):
        yt[a] = y[a] + h * (K[0, a] / 3.0)
    _rhs(yt, K[1], n, m0, r0, EA, cb, ct, ncol)
    for a in range(nst):
        yt[a] = y[a] + h * (2.0 / 3.0 * K[1, a])
    _rhs(yt, K[2], n, m0, r0, EA, cb, ct, ncol)
    for a in range(nst):
        yt[a] = y[a] + h * (K[0, a] / 12.0 + K[1, a] / 3.0 - K[2, a] / 12.0)
    _rhs(yt, K[3], n, m0, r0, EA, cb, ct, ncol)
    for a in range(nst):
        yt[a] = y[a] + h * (-K[0, a] / 16.0 + 9.0 / 8.0 * K[1, a] - 3.0 / 16.0 * K[2, a] - 3.0 / 8.0 * K[3, a])
    _rhs(yt, K[4], n, m0, r0, EA, cb, ct, ncol)
    for a in range(nst):
        yt[a] = y[a] + h * (9.0 / 8.0 * K[1, a] - 3.0 / 8.0 * K[2, a] - 0.75 * K[3, a] + 0.5 * K[4, a])
    _rhs(yt, K[5], n, m0, r0, EA, cb, ct, ncol)
    for a in range(nst):
        yt[a] = y[a] + h * (9.0 / 44.0 * K[0, a] - 9.0 / 11.0 * K[1, a] + 63.0 / 44.0 * K[2, a]
                            + 18.0 / 11.0 * K[3, a] - 16.0 / 11.0 * K[5, a])
    _rhs(yt, K[6], n, m0, r0, EA, cb, ct, ncol)
    for a in range(nst):
        y[a] += h * (11.0 / 120.0 * (K[0, a] + K[6, a]) + 27.0 / 40.0 * (K[2, a] + K[3, a])
                     - 4.0 / 15.0 * (K[4, a] + K[5, a]))


@njit(cache=True)
def closure(y, P_target, R_target, ncol, g, J, MAt):
    """Closure residual of a chain at its upper end, and its derivatives.

    ``g = [r_tip − P_target ; vee(skew(R_tip R_targetᵀ))]`` (mm, rad).  With ``ncol = 6``
    also ``J = ∂g/∂(n, m0)`` (6×6) and ``MAt = ½(tr A·I − Aᵀ)`` (3×3, ``A = R_tip R_targetᵀ``),
    the derivative of the rotation residual w.r.t. a spatial rotation ``δφ`` of the target
    (``∂g_rot/∂φ = −MAt``).

    Returns
    -------
    float
        ``max |g|``.
    """
    A = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            s = 0.0
            for c in range(3):
                s += y[3 + 3 * a + c] * R_target[b, c]
            A[a, b] = s
    g[0] = y[0] - P_target[0]
    g[1] = y[1] - P_target[1]
    g[2] = y[2] - P_target[2]
    g[3] = 0.5 * (A[2, 1] - A[1, 2])
    g[4] = 0.5 * (A[0, 2] - A[2, 0])
    g[5] = 0.5 * (A[1, 0] - A[0, 1])
    gmax = 0.0
    for a in range(6):
        if not (abs(g[a]) <= gmax):  # NaN-safe: a NaN residual makes gmax NaN
            gmax = abs(g[a])
    if ncol == 0:
        return gmax
    tr = A[0, 0] + A[1, 1] + A[2, 2]
    for a in range(3):
        for b in range(3):
            MAt[a, b] = -0.5 * A[b, a]
        MAt[a, a] += 0.5 * tr
    for k in range(6):
        for a in range(3):
            J[a, k] = y[OFF_DR + 3 * k + a]
        # d g_rot = ½(tr A I − A) dθ_tip
        t0 = y[OFF_DT + 3 * k]
        t1 = y[OFF_DT + 3 * k + 1]
        t2 = y[OFF_DT + 3 * k + 2]
        for a in range(3):
            J[3 + a, k] = 0.5 * (tr * (t0 if a == 0 else (t1 if a == 1 else t2))) - 0.5 * (
                A[a, 0] * t0 + A[a, 1] * t1 + A[a, 2] * t2
            )
    return gmax
