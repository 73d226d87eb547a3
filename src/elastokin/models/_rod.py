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

The six chains of the platform are integrated together, in lock-step (they share the number
of segments and of steps per segment; lengths and sections are per chain): every array has the
chain as its last, contiguous axis (``N_CHAINS`` lanes), so the compiled loops over the chains
are vectorised (SIMD) and six independent dependency chains overlap — 2.5× faster than one
chain after the other, with the same arithmetic per chain.

Layout of the state ``Y`` (shape ``(N_STATE, N_CHAINS)``, column c = chain c): ``r`` at rows
0:3, ``R`` row-major at 3:12, ``δr`` for column k at ``12 + 3k``, ``δθ`` for column k at
``30 + 3k`` (k = 0..5: δn_x, δn_y, δn_z, δm0_x, δm0_y, δm0_z).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


#: Columns of the per-segment property table ``seg[c, j]``.
SEG_LENGTH, SEG_EA, SEG_EI, SEG_GJ, SEG_RADIUS = 0, 1, 2, 3, 4
N_SEG_PROPS = 5
N_STATE = 48
OFF_DR = 12
OFF_DT = 30
#: Chains integrated together (the lanes of every kernel array).
N_CHAINS = 6
#: Floating-point contract of the kernels: fused multiply-add, reassociation (so the loops over
#: the chains vectorise) and reciprocals; NaN and infinity keep their IEEE meaning (the
#: solvers test for them).
FASTMATH = {"contract", "reassoc", "arcp", "nsz"}


@njit(cache=True, fastmath=FASTMATH)
def _rhs(Y, dY, lam, r0, iEA, cb, ct, ncol):
    """Right-hand side of the rod ODE and of its variations (``ncol`` = 0 or 6), every chain."""
    for c in range(N_CHAINS):
        ex = Y[0, c] - r0[0, c]
        ey = Y[1, c] - r0[1, c]
        ez = Y[2, c] - r0[2, c]
        n0, n1, n2 = lam[0, c], lam[1, c], lam[2, c]
        mx = lam[3, c] + n1 * ez - n2 * ey
        my = lam[4, c] + n2 * ex - n0 * ez
        mz = lam[5, c] + n0 * ey - n1 * ex
        R00, R01, R02 = Y[3, c], Y[4, c], Y[5, c]
        R10, R11, R12 = Y[6, c], Y[7, c], Y[8, c]
        R20, R21, R22 = Y[9, c], Y[10, c], Y[11, c]
        # d3 = third column of R
        T = n0 * R02 + n1 * R12 + n2 * R22
        f = 1.0 + T * iEA[c]
        dY[0, c] = f * R02
        dY[1, c] = f * R12
        dY[2, c] = f * R22
        # kappa = C^-1 R^T m
        k0 = (R00 * mx + R10 * my + R20 * mz) * cb[c]
        k1 = (R01 * mx + R11 * my + R21 * mz) * cb[c]
        k2 = (R02 * mx + R12 * my + R22 * mz) * ct[c]
        # R' = R [kappa]x
        dY[3, c] = R01 * k2 - R02 * k1
        dY[4, c] = R02 * k0 - R00 * k2
        dY[5, c] = R00 * k1 - R01 * k0
        dY[6, c] = R11 * k2 - R12 * k1
        dY[7, c] = R12 * k0 - R10 * k2
        dY[8, c] = R10 * k1 - R11 * k0
        dY[9, c] = R21 * k2 - R22 * k1
        dY[10, c] = R22 * k0 - R20 * k2
        dY[11, c] = R20 * k1 - R21 * k0
    if ncol == 0:
        return
    for c in range(N_CHAINS):
        ex = Y[0, c] - r0[0, c]
        ey = Y[1, c] - r0[1, c]
        ez = Y[2, c] - r0[2, c]
        n0, n1, n2 = lam[0, c], lam[1, c], lam[2, c]
        mx = lam[3, c] + n1 * ez - n2 * ey
        my = lam[4, c] + n2 * ex - n0 * ez
        mz = lam[5, c] + n0 * ey - n1 * ex
        R00, R01, R02 = Y[3, c], Y[4, c], Y[5, c]
        R10, R11, R12 = Y[6, c], Y[7, c], Y[8, c]
        R20, R21, R22 = Y[9, c], Y[10, c], Y[11, c]
        f = 1.0 + (n0 * R02 + n1 * R12 + n2 * R22) * iEA[c]
        ie = iEA[c]
        cbc = cb[c]
        ctc = ct[c]
        for k in range(6):
            # column k: δλ = unit vector k; u = δn, w = δm0 (0/1 selectors)
            u0 = 1.0 if k == 0 else 0.0
            u1 = 1.0 if k == 1 else 0.0
            u2 = 1.0 if k == 2 else 0.0
            w0 = 1.0 if k == 3 else 0.0
            w1 = 1.0 if k == 4 else 0.0
            w2 = 1.0 if k == 5 else 0.0
            a = OFF_DR + 3 * k
            b = OFF_DT + 3 * k
            drx, dry, drz = Y[a, c], Y[a + 1, c], Y[a + 2, c]
            dtx, dty, dtz = Y[b, c], Y[b + 1, c], Y[b + 2, c]
            # δm = δm0 + δn × (r − r0) + n × δr
            dmx = w0 + u1 * ez - u2 * ey + n1 * drz - n2 * dry
            dmy = w1 + u2 * ex - u0 * ez + n2 * drx - n0 * drz
            dmz = w2 + u0 * ey - u1 * ex + n0 * dry - n1 * drx
            # δd3 = δθ × d3
            q0 = dty * R22 - dtz * R12
            q1 = dtz * R02 - dtx * R22
            q2 = dtx * R12 - dty * R02
            dT = u0 * R02 + u1 * R12 + u2 * R22 + n0 * q0 + n1 * q1 + n2 * q2
            g = dT * ie
            dY[a, c] = g * R02 + f * q0
            dY[a + 1, c] = g * R12 + f * q1
            dY[a + 2, c] = g * R22 + f * q2
            # δθ' = R C⁻¹ Rᵀ (δm + m × δθ)
            v0 = dmx + my * dtz - mz * dty
            v1 = dmy + mz * dtx - mx * dtz
            v2 = dmz + mx * dty - my * dtx
            s0 = (R00 * v0 + R10 * v1 + R20 * v2) * cbc
            s1 = (R01 * v0 + R11 * v1 + R21 * v2) * cbc
            s2 = (R02 * v0 + R12 * v1 + R22 * v2) * ctc
            dY[b, c] = R00 * s0 + R01 * s1 + R02 * s2
            dY[b + 1, c] = R10 * s0 + R11 * s1 + R12 * s2
            dY[b + 2, c] = R20 * s0 + R21 * s1 + R22 * s2


@njit(cache=True, fastmath=FASTMATH)
def _von_mises(Y, c, lam, r0, area, section_modulus):
    """Max von Mises stress on the section surface of chain ``c`` at the state ``Y``, MPa.

    Axial ``N/A`` plus bending ``|M_b|/W`` at the outer fibre where they add, torsion
    ``τ = T/(2W)`` (``W_p = J/r = 2W`` for a solid circle): ``σ_vM = √(σ² + 3τ²)``.
    """
    ex = Y[0, c] - r0[0, c]
    ey = Y[1, c] - r0[1, c]
    ez = Y[2, c] - r0[2, c]
    n0, n1, n2 = lam[0, c], lam[1, c], lam[2, c]
    mx = lam[3, c] + n1 * ez - n2 * ey
    my = lam[4, c] + n2 * ex - n0 * ez
    mz = lam[5, c] + n0 * ey - n1 * ex
    d0, d1, d2 = Y[5, c], Y[8, c], Y[11, c]
    N = n0 * d0 + n1 * d1 + n2 * d2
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
def make_work():
    """Scratch arrays of :func:`integrate_chains`: (stages + 1) states, lane copies, step sizes."""
    return (np.zeros((8, N_STATE, N_CHAINS)), np.zeros((6, N_CHAINS)), np.zeros((3, N_CHAINS)),
            np.zeros((4, N_CHAINS)))


@njit(cache=True, fastmath=FASTMATH)
def integrate_chains(r0, R0, lam, seg, steps, ncol, Y, work, stress, rkb, want_stress=False):
    """Integrate every chain from its lower clamp to its upper end (all chains in lock-step).

    Parameters
    ----------
    r0 : ndarray, shape (N_CHAINS, 3)
        Lower clamp positions (slider at ``s``), base frame, mm.
    R0 : ndarray, shape (N_CHAINS, 3, 3)
        Lower clamp section frames (``d3`` along the home leg axis).
    lam : ndarray, shape (N_CHAINS, 6)
        Per chain ``(n, m0)``: force (N) and moment at the lower clamp (N·mm), base frame.
    seg : ndarray, shape (N_CHAINS, 3, N_SEG_PROPS)
        Per chain and segment: length (mm), EA (N), EI (N·mm²), GJ (N·mm²), radius (mm).
    steps : ndarray of int, shape (3,)
        Runge–Kutta steps per segment (equal steps; a step always ends at a segment end).
    ncol : int
        0 (state only) or 6 (state and the variations w.r.t. ``(n, m0)``).
    Y : ndarray, shape (N_STATE, N_CHAINS)
        Output: states at the upper ends (see module docstring).
    work : tuple
        Scratch from :func:`make_work`.
    stress : ndarray, shape (N_CHAINS, 2)
        Output (when ``want_stress``): max von Mises stress (MPa) over the step nodes of the
        lower and upper flexures.
    rkb : ndarray
        Weights of the Butcher tableau (see ``TABLEAUX``); the steps are coded with the
        coefficients as literals (``_step_rk6``, ``_step_rk4``), selected by the number of stages.
    want_stress : bool
        Track the flexure stresses (off inside Newton iterations).
    """
    K, L, P0, prop = work
    nst = 12 + 6 * ncol
    ns = rkb.shape[0]
    for c in range(N_CHAINS):
        for a in range(6):
            L[a, c] = lam[c, a]
        for a in range(3):
            P0[a, c] = r0[c, a]
            Y[a, c] = r0[c, a]
            for b in range(3):
                Y[3 + 3 * a + b, c] = R0[c, a, b]
    for a in range(12, N_STATE):
        for c in range(N_CHAINS):
            Y[a, c] = 0.0
    h, iEA, cb, ct = prop[0], prop[1], prop[2], prop[3]
    for j in range(3):
        nsteps = steps[j]
        for c in range(N_CHAINS):
            h[c] = seg[c, j, SEG_LENGTH] / nsteps
            iEA[c] = 1.0 / seg[c, j, SEG_EA]
            cb[c] = 1.0 / seg[c, j, SEG_EI]
            ct[c] = 1.0 / seg[c, j, SEG_GJ]
        sidx = 0 if j == 0 else (1 if j == 2 else -1)
        if want_stress and sidx >= 0:
            _track_stress(Y, L, P0, seg, j, stress, sidx, True)
        for _ in range(nsteps):
            if ns == 7:
                _step_rk6(Y, h, K, nst, L, P0, iEA, cb, ct, ncol)
            else:
                _step_rk4(Y, h, K, nst, L, P0, iEA, cb, ct, ncol)
            if want_stress and sidx >= 0:
                _track_stress(Y, L, P0, seg, j, stress, sidx, False)


@njit(cache=True)
def _track_stress(Y, L, P0, seg, j, stress, sidx, first):
    for c in range(N_CHAINS):
        rad = seg[c, j, SEG_RADIUS]
        vm = _von_mises(Y, c, L, P0, math.pi * rad * rad, math.pi * rad * rad * rad / 4.0)
        if first or vm > stress[c, sidx]:
            stress[c, sidx] = vm


@njit(cache=True, fastmath=FASTMATH)
def _step_rk4(Y, h, K, nst, L, P0, iEA, cb, ct, ncol):
    """One classical RK4 step of every chain (the ``"rk4"`` tableau, coefficients as literals)."""
    yt = K[7]
    _rhs(Y, K[0], L, P0, iEA, cb, ct, ncol)
    for a in range(nst):
        for c in range(N_CHAINS):
            yt[a, c] = Y[a, c] + 0.5 * h[c] * K[0, a, c]
    _rhs(yt, K[1], L, P0, iEA, cb, ct, ncol)
    for a in range(nst):
        for c in range(N_CHAINS):
            yt[a, c] = Y[a, c] + 0.5 * h[c] * K[1, a, c]
    _rhs(yt, K[2], L, P0, iEA, cb, ct, ncol)
    for a in range(nst):
        for c in range(N_CHAINS):
            yt[a, c] = Y[a, c] + h[c] * K[2, a, c]
    _rhs(yt, K[3], L, P0, iEA, cb, ct, ncol)
    for a in range(nst):
        for c in range(N_CHAINS):
            Y[a, c] += h[c] / 6.0 * (K[0, a, c] + 2.0 * (K[1, a, c] + K[2, a, c]) + K[3, a, c])


@njit(cache=True, fastmath=FASTMATH)
def _step_rk6(Y, h, K, nst, L, P0, iEA, cb, ct, ncol):
    """One step of Butcher's 7-stage 6th-order method, every chain (``"rk6"``, as literals)."""
    yt = K[7]
    _rhs(Y, K[0], L, P0, iEA, cb, ct, ncol)
    for a in range(nst):
        for c in range(N_CHAINS):
            yt[a, c] = Y[a, c] + h[c] * (K[0, a, c] / 3.0)
    _rhs(yt, K[1], L, P0, iEA, cb, ct, ncol)
    for a in range(nst):
        for c in range(N_CHAINS):
            yt[a, c] = Y[a, c] + h[c] * (2.0 / 3.0 * K[1, a, c])
    _rhs(yt, K[2], L, P0, iEA, cb, ct, ncol)
    for a in range(nst):
        for c in range(N_CHAINS):
            yt[a, c] = Y[a, c] + h[c] * (K[0, a, c] / 12.0 + K[1, a, c] / 3.0 - K[2, a, c] / 12.0)
    _rhs(yt, K[3], L, P0, iEA, cb, ct, ncol)
    for a in range(nst):
        for c in range(N_CHAINS):
            yt[a, c] = Y[a, c] + h[c] * (-K[0, a, c] / 16.0 + 9.0 / 8.0 * K[1, a, c] - 3.0 / 16.0 * K[2, a, c]
                                         - 3.0 / 8.0 * K[3, a, c])
    _rhs(yt, K[4], L, P0, iEA, cb, ct, ncol)
    for a in range(nst):
        for c in range(N_CHAINS):
            yt[a, c] = Y[a, c] + h[c] * (9.0 / 8.0 * K[1, a, c] - 3.0 / 8.0 * K[2, a, c] - 0.75 * K[3, a, c]
                                         + 0.5 * K[4, a, c])
    _rhs(yt, K[5], L, P0, iEA, cb, ct, ncol)
    for a in range(nst):
        for c in range(N_CHAINS):
            yt[a, c] = Y[a, c] + h[c] * (9.0 / 44.0 * K[0, a, c] - 9.0 / 11.0 * K[1, a, c] + 63.0 / 44.0 * K[2, a, c]
                                         + 18.0 / 11.0 * K[3, a, c] - 16.0 / 11.0 * K[5, a, c])
    _rhs(yt, K[6], L, P0, iEA, cb, ct, ncol)
    for a in range(nst):
        for c in range(N_CHAINS):
            Y[a, c] += h[c] * (11.0 / 120.0 * (K[0, a, c] + K[6, a, c]) + 27.0 / 40.0 * (K[2, a, c] + K[3, a, c])
                               - 4.0 / 15.0 * (K[4, a, c] + K[5, a, c]))


@njit(cache=True)
def closure(Y, c, P_target, R_target, ncol, g, J, MAt, A):
    """Closure residual of chain ``c`` at its upper end, and its derivatives.

    ``g = [r_tip − P_target ; vee(skew(R_tip R_targetᵀ))]`` (mm, rad).  With ``ncol = 6``
    also ``J = ∂g/∂(n, m0)`` (6×6) and ``MAt = ½(tr A·I − Aᵀ)`` (3×3, ``A = R_tip R_targetᵀ``),
    the derivative of the rotation residual w.r.t. a spatial rotation ``δφ`` of the target
    (``∂g_rot/∂φ = −MAt``).

    ``A`` (3×3) is scratch.

    Returns
    -------
    float
        ``max |g|``.
    """
    for a in range(3):
        for b in range(3):
            s = 0.0
            for k in range(3):
                s += Y[3 + 3 * a + k, c] * R_target[b, k]
            A[a, b] = s
    g[0] = Y[0, c] - P_target[0]
    g[1] = Y[1, c] - P_target[1]
    g[2] = Y[2, c] - P_target[2]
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
            J[a, k] = Y[OFF_DR + 3 * k + a, c]
        # d g_rot = ½(tr A I − A) dθ_tip
        t0 = Y[OFF_DT + 3 * k, c]
        t1 = Y[OFF_DT + 3 * k + 1, c]
        t2 = Y[OFF_DT + 3 * k + 2, c]
        for a in range(3):
            J[3 + a, k] = 0.5 * (tr * (t0 if a == 0 else (t1 if a == 1 else t2))) - 0.5 * (
                A[a, 0] * t0 + A[a, 1] * t1 + A[a, 2] * t2
            )
    return gmax
