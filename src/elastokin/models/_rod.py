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

Shear (``NonlinearModel(shear=True)``, the integrator's ``shear`` variant): each segment is a
Simo–Reissner rod, material strain ``Rᵀ r' − e3 = C_v⁻¹ Rᵀ n`` with ``C_v = diag(κGA, κGA, EA)``::

    r'  = (1 + ε) d3 + (n − (n·d3) d3) / κGA
    δr' = (as above) + (δn − δN d3 − N δd3) / κGA,   N = n·d3,  δN = δn·d3 + n·δd3

``m(S) = m0 + n × (r − r0)`` still holds (``m' = −r' × n`` whatever ``r'`` is), so the unknowns,
the state and the Newton structure are unchanged; only these terms are added (``rhs_shear``:
``rhs`` and then the shear terms, compiled only in the shear variant, so the shear-free steps
are the code they were).

Discretisation: an explicit Runge–Kutta method (default Butcher's 6th order, or the classical
4th order) on ``(r, R, δr, δθ)`` with a fixed number
of equal steps per segment (the solution is smooth inside a segment and only its derivatives
jump at the segment ends, where a step always ends), so the error falls as ``h⁶`` (``h⁴``).
This module is the single source of truth for the chain mechanics; the platform solvers in
:mod:`elastokin.models.nonlinear` call it.

The six chains of the platform are integrated together, in lock-step (they share the number
of segments and of steps per segment; lengths and sections are per chain): every array has the
chain as its last, contiguous axis (the *lanes*), and the Runge–Kutta loops run over the lanes
in one flat buffer at compile-time row offsets (``_make_integrator``), which LLVM vectorises
(SIMD) — 2.3× faster (state) and 1.9× (state and tangent) than the same loops on separate
arrays, which it left scalar.

Layout of the state ``Y`` (shape ``(N_STATE, N_CHAINS)``, column c = chain c): ``r`` at rows
0:3, ``R`` row-major at 3:12, ``δr`` for column k at ``12 + 3k``, ``δθ`` for column k at
``30 + 3k`` (k = 0..5: δn_x, δn_y, δn_z, δm0_x, δm0_y, δm0_z).
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, cfunc, njit, types

from ._kernels import kernel_only, variant


#: Columns of the per-segment property table ``seg[c, j]`` (SEG_GA: the shear stiffness κGA, N,
#: read by the shear variant only).
SEG_LENGTH, SEG_EA, SEG_EI, SEG_GJ, SEG_RADIUS, SEG_GA = 0, 1, 2, 3, 4, 5
N_SEG_PROPS = 6
N_STATE = 48
OFF_DR = 12
OFF_DT = 30
#: Chains integrated together (the lanes of every kernel array).
N_CHAINS = 6
#: ``ncol`` of :func:`integrate_chains`: the state only, or the state and its variations w.r.t.
#: the six base unknowns.  numpy scalars, not Python ints: numba compiles a kernel once per
#: value of a literal ``int`` argument, while a numpy scalar is a run-time value (one compile).
STATE_ONLY, WITH_TANGENT = np.int64(0), np.int64(6)
#: ``want_stress`` of :func:`integrate_chains` (numpy booleans: run-time values, as above).
NO_STRESS, STRESS = np.False_, np.True_
#: Floating-point contract of the kernels: fused multiply-add, reassociation (so the loops over
#: the chains vectorise) and reciprocals; NaN and infinity keep their IEEE meaning (the
#: solvers test for them).
FASTMATH = {"contract", "reassoc", "arcp", "nsz"}


@njit(inline="always", fastmath=FASTMATH)
def _section_forces(Y, c, lam, r0):
    """Section forces of chain ``c`` at the state ``Y``: axial force ``N`` (N), torque ``T``,
    bending moment ``|M_b|`` (N·mm) and transverse shear force ``V = |n − N d3|`` (N).

    ``m = m0 + n × (r − r0)`` about ``r`` (module docstring), ``d3`` the section normal.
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
def _von_mises_shear(Y, c, lam, r0, area, section_modulus):
    """Von Mises stress at the surface points of the bending neutral axis, with transverse shear, MPa.

    There the bending stress is zero and the transverse shear is largest: axial ``N/A``, and the
    shear of torsion ``T/(2W)`` plus the transverse shear ``4V/(3A)`` (``V = |n − N d3|``; the
    elementary (Jourawski) maximum for a solid circle) taken as adding — they are collinear at
    the surface point on the neutral axis when the shear force is normal to the bending moment
    (a cantilever), an upper bound otherwise: ``σ_vM = √((N/A)² + 3 (τ_T + τ_V)²)``.
    """
    N, T, _, V = _section_forces(Y, c, lam, r0)
    tau = abs(T) / (2.0 * section_modulus) + 4.0 * V / (3.0 * area)
    sigma = abs(N) / area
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
        np.array(
            [
                [0, 0, 0, 0, 0, 0, 0],
                [1 / 3, 0, 0, 0, 0, 0, 0],
                [0, 2 / 3, 0, 0, 0, 0, 0],
                [1 / 12, 1 / 3, -1 / 12, 0, 0, 0, 0],
                [-1 / 16, 9 / 8, -3 / 16, -3 / 8, 0, 0, 0],
                [0, 9 / 8, -3 / 8, -3 / 4, 1 / 2, 0, 0],
                [9 / 44, -9 / 11, 63 / 44, 18 / 11, 0, -16 / 11, 0],
            ]
        ),
        np.array([11 / 120, 0, 27 / 40, 27 / 40, -4 / 15, -4 / 15, 11 / 120]),
    ),
}
#: Order of accuracy of each tableau.
ORDERS = {"rk4": 4, "rk6": 6}


# -------------------------------------------------------------------------------------------
# The integrator, compiled once per lane count
# -------------------------------------------------------------------------------------------
# Every array the Runge–Kutta loops touch lives in one flat buffer ``W`` of rows of ``lanes``
# numbers, at row offsets that are compile-time constants, indexed with unsigned integers.
# That is what lets LLVM's loop vectoriser prove the loads and stores independent (one base
# pointer, constant distances; no negative-index wrap-around) and vectorise every loop over
# the lanes: 2.3× (state) and 1.9× (state and tangent) faster than the same arithmetic on
# separate 2-D arrays, which it left scalar.  Rows of ``W``:
_ROW_Y = 0  # state (N_STATE rows)
_ROW_K = N_STATE  # Runge–Kutta stages 0..6 (N_STATE rows each)
_ROW_YT = 8 * N_STATE  # the stage argument
_ROW_LAM = 9 * N_STATE  # λ = (n, m0), 6 rows
_ROW_P0 = _ROW_LAM + 6  # lower clamp positions, 3 rows
_ROW_IEA, _ROW_CB, _ROW_CT = _ROW_P0 + 3, _ROW_P0 + 4, _ROW_P0 + 5  # 1/EA, 1/EI, 1/GJ per segment
_ROW_HH = _ROW_P0 + 6  # the step size of each lane, repeated on N_STATE rows (flat stage loops)
_ROW_IGA = _ROW_HH + N_STATE  # 1/κGA per segment (the shear variant only)
_ROWS = _ROW_IGA + 1


def _make_integrator(lanes):
    """Compile :func:`integrate_chains` for ``lanes`` chains in lock-step (a compile-time constant)."""
    U = np.uint64
    UL = U(lanes)

    def row(r):
        return U(r * lanes)

    LAM, P0, IEA, CB, CT = row(_ROW_LAM), row(_ROW_P0), row(_ROW_IEA), row(_ROW_CB), row(_ROW_CT)
    YT, HH, IGA = row(_ROW_YT), row(_ROW_HH), row(_ROW_IGA)
    Y0 = row(_ROW_Y)
    K0, K1, K2, K3, K4, K5, K6 = (row(_ROW_K + j * N_STATE) for j in range(7))
    DR, DT = U(OFF_DR * lanes), U(OFF_DT * lanes)
    # row offsets 2..11 as constants: ``W[d + S3]`` is one addition to type, ``W[d + U(3) * UL]`` three
    S2, S3, S4, S5, S6, S7, S8, S9, S10, S11 = (U(k * lanes) for k in range(2, 12))

    @njit(inline="always", fastmath=FASTMATH)
    def lane_state(W, y, c):
        """Lane ``c`` of the state at row offset ``y``: ``r − r0``, ``n``, ``m`` (about ``r``),
        ``R`` (row-major), the stretch ``1 + n·d3/EA`` and ``1/EA``, ``1/EI``, ``1/GJ``."""
        ex = W[y] - W[P0 + c]
        ey = W[y + UL] - W[P0 + UL + c]
        ez = W[y + S2] - W[P0 + S2 + c]
        n0, n1, n2 = W[LAM + c], W[LAM + UL + c], W[LAM + S2 + c]
        mx = W[LAM + S3 + c] + n1 * ez - n2 * ey
        my = W[LAM + S4 + c] + n2 * ex - n0 * ez
        mz = W[LAM + S5 + c] + n0 * ey - n1 * ex
        R00, R01, R02 = W[y + S3], W[y + S4], W[y + S5]
        R10, R11, R12 = W[y + S6], W[y + S7], W[y + S8]
        R20, R21, R22 = W[y + S9], W[y + S10], W[y + S11]
        ie = W[IEA + c]
        # r' = (1 + n·d3/EA) d3, d3 = third column of R
        f = 1.0 + (n0 * R02 + n1 * R12 + n2 * R22) * ie
        return (
            ex,
            ey,
            ez,
            n0,
            n1,
            n2,
            mx,
            my,
            mz,
            R00,
            R01,
            R02,
            R10,
            R11,
            R12,
            R20,
            R21,
            R22,
            f,
            ie,
            W[CB + c],
            W[CT + c],
        )

    @kernel_only(cache=False, forceinline=True, fastmath=FASTMATH)
    def rhs(W, src, dst, nst):
        """Right-hand side of the rod ODE (and, for ``nst`` = N_STATE rows, of its variations)
        at rows ``src`` into rows ``dst`` (constant offsets at every call site), every lane.

        Compiled once by numba and inlined by LLVM (``forceinline``: the ``alwaysinline``
        attribute) at each call site, where the offsets become constants and the lane loops
        vectorise."""
        for c in range(UL):
            (ex, ey, ez, n0, n1, n2, mx, my, mz, R00, R01, R02, R10, R11, R12, R20, R21, R22, f, ie, cb, ct) = (
                lane_state(W, src + c, c)
            )
            # κ = C⁻¹ Rᵀ m, R' = R [κ]×
            k0 = (R00 * mx + R10 * my + R20 * mz) * cb
            k1 = (R01 * mx + R11 * my + R21 * mz) * cb
            k2 = (R02 * mx + R12 * my + R22 * mz) * ct
            d = dst + c
            W[d] = f * R02
            W[d + UL] = f * R12
            W[d + S2] = f * R22
            W[d + S3] = R01 * k2 - R02 * k1
            W[d + S4] = R02 * k0 - R00 * k2
            W[d + S5] = R00 * k1 - R01 * k0
            W[d + S6] = R11 * k2 - R12 * k1
            W[d + S7] = R12 * k0 - R10 * k2
            W[d + S8] = R10 * k1 - R11 * k0
            W[d + S9] = R21 * k2 - R22 * k1
            W[d + S10] = R22 * k0 - R20 * k2
            W[d + S11] = R20 * k1 - R21 * k0
        if nst == 12:
            return
        for c in range(UL):  # a second loop: a branch inside the first would stop vectorisation
            y = src + c
            d = dst + c
            (ex, ey, ez, n0, n1, n2, mx, my, mz, R00, R01, R02, R10, R11, R12, R20, R21, R22, f, ie, cb, ct) = (
                lane_state(W, y, c)
            )
            for k in range(6):
                # column k: δλ = unit vector k; u = δn, w = δm0 (0/1 selectors)
                u0 = 1.0 if k == 0 else 0.0
                u1 = 1.0 if k == 1 else 0.0
                u2 = 1.0 if k == 2 else 0.0
                w0 = 1.0 if k == 3 else 0.0
                w1 = 1.0 if k == 4 else 0.0
                w2 = 1.0 if k == 5 else 0.0
                a = y + DR + U(3 * k) * UL
                b = y + DT + U(3 * k) * UL
                drx, dry, drz = W[a], W[a + UL], W[a + S2]
                dtx, dty, dtz = W[b], W[b + UL], W[b + S2]
                # δm = δm0 + δn × (r − r0) + n × δr
                dmx = w0 + u1 * ez - u2 * ey + n1 * drz - n2 * dry
                dmy = w1 + u2 * ex - u0 * ez + n2 * drx - n0 * drz
                dmz = w2 + u0 * ey - u1 * ex + n0 * dry - n1 * drx
                # δd3 = δθ × d3
                q0 = dty * R22 - dtz * R12
                q1 = dtz * R02 - dtx * R22
                q2 = dtx * R12 - dty * R02
                g = (u0 * R02 + u1 * R12 + u2 * R22 + n0 * q0 + n1 * q1 + n2 * q2) * ie
                a = d + DR + U(3 * k) * UL
                W[a] = g * R02 + f * q0
                W[a + UL] = g * R12 + f * q1
                W[a + S2] = g * R22 + f * q2
                # δθ' = R C⁻¹ Rᵀ (δm + m × δθ)
                v0 = dmx + my * dtz - mz * dty
                v1 = dmy + mz * dtx - mx * dtz
                v2 = dmz + mx * dty - my * dtx
                s0 = (R00 * v0 + R10 * v1 + R20 * v2) * cb
                s1 = (R01 * v0 + R11 * v1 + R21 * v2) * cb
                s2 = (R02 * v0 + R12 * v1 + R22 * v2) * ct
                b = d + DT + U(3 * k) * UL
                W[b] = R00 * s0 + R01 * s1 + R02 * s2
                W[b + UL] = R10 * s0 + R11 * s1 + R12 * s2
                W[b + S2] = R20 * s0 + R21 * s1 + R22 * s2

    @kernel_only(cache=False, forceinline=True, fastmath=FASTMATH)
    def rhs_shear(W, src, dst, nst):
        """:func:`rhs` plus the Simo–Reissner shear terms (the ``shear`` variant, docs/nonlinear.md):
        ``r' += R diag(1/κGA, 1/κGA, 0) Rᵀ n = (n − N d3)/κGA`` and its variation
        ``(δn − δN d3 − N δd3)/κGA`` (``N = n·d3``, ``δN = δn·d3 + n·δd3``, ``δd3 = δθ × d3``)."""
        rhs(W, src, dst, nst)
        for c in range(UL):
            y = src + c
            d = dst + c
            n0, n1, n2 = W[LAM + c], W[LAM + UL + c], W[LAM + S2 + c]
            R02, R12, R22 = W[y + S5], W[y + S8], W[y + S11]
            ig = W[IGA + c]
            N = n0 * R02 + n1 * R12 + n2 * R22
            W[d] += ig * (n0 - N * R02)
            W[d + UL] += ig * (n1 - N * R12)
            W[d + S2] += ig * (n2 - N * R22)
        if nst == 12:
            return
        for c in range(UL):
            y = src + c
            d = dst + c
            n0, n1, n2 = W[LAM + c], W[LAM + UL + c], W[LAM + S2 + c]
            R02, R12, R22 = W[y + S5], W[y + S8], W[y + S11]
            ig = W[IGA + c]
            N = n0 * R02 + n1 * R12 + n2 * R22
            for k in range(6):
                u0 = 1.0 if k == 0 else 0.0
                u1 = 1.0 if k == 1 else 0.0
                u2 = 1.0 if k == 2 else 0.0
                b = y + DT + U(3 * k) * UL
                dtx, dty, dtz = W[b], W[b + UL], W[b + S2]
                q0 = dty * R22 - dtz * R12
                q1 = dtz * R02 - dtx * R22
                q2 = dtx * R12 - dty * R02
                dN = u0 * R02 + u1 * R12 + u2 * R22 + n0 * q0 + n1 * q1 + n2 * q2
                a = d + DR + U(3 * k) * UL
                W[a] += ig * (u0 - dN * R02 - N * q0)
                W[a + UL] += ig * (u1 - dN * R12 - N * q1)
                W[a + S2] += ig * (u2 - dN * R22 - N * q2)

    def make_steps(rhs, theory):
        """The Runge–Kutta steps on a right-hand side: :func:`rhs` (no shear) or :func:`rhs_shear`."""

        @kernel_only(cache=False, fastmath=FASTMATH)
        @variant(theory)  # one symbol name per rod theory (_kernels.variant)
        def step_rk6(W, nst):
            """One step of Butcher's 7-stage 6th-order method (``"rk6"``, coefficients as literals)
            on the first ``nst`` rows of the state (12: state only; N_STATE: with the tangent)."""
            rhs(W, Y0, K0, nst)
            for i in range(U(nst) * UL):
                W[YT + i] = W[Y0 + i] + W[HH + i] * (W[K0 + i] / 3.0)
            rhs(W, YT, K1, nst)
            for i in range(U(nst) * UL):
                W[YT + i] = W[Y0 + i] + W[HH + i] * (2.0 / 3.0 * W[K1 + i])
            rhs(W, YT, K2, nst)
            for i in range(U(nst) * UL):
                W[YT + i] = W[Y0 + i] + W[HH + i] * (W[K0 + i] / 12.0 + W[K1 + i] / 3.0 - W[K2 + i] / 12.0)
            rhs(W, YT, K3, nst)
            for i in range(U(nst) * UL):
                W[YT + i] = W[Y0 + i] + W[HH + i] * (
                    -W[K0 + i] / 16.0 + 9.0 / 8.0 * W[K1 + i] - 3.0 / 16.0 * W[K2 + i] - 3.0 / 8.0 * W[K3 + i]
                )
            rhs(W, YT, K4, nst)
            for i in range(U(nst) * UL):
                W[YT + i] = W[Y0 + i] + W[HH + i] * (
                    9.0 / 8.0 * W[K1 + i] - 3.0 / 8.0 * W[K2 + i] - 0.75 * W[K3 + i] + 0.5 * W[K4 + i]
                )
            rhs(W, YT, K5, nst)
            for i in range(U(nst) * UL):
                W[YT + i] = W[Y0 + i] + W[HH + i] * (
                    9.0 / 44.0 * W[K0 + i]
                    - 9.0 / 11.0 * W[K1 + i]
                    + 63.0 / 44.0 * W[K2 + i]
                    + 18.0 / 11.0 * W[K3 + i]
                    - 16.0 / 11.0 * W[K5 + i]
                )
            rhs(W, YT, K6, nst)
            for i in range(U(nst) * UL):
                W[Y0 + i] += W[HH + i] * (
                    11.0 / 120.0 * (W[K0 + i] + W[K6 + i])
                    + 27.0 / 40.0 * (W[K2 + i] + W[K3 + i])
                    - 4.0 / 15.0 * (W[K4 + i] + W[K5 + i])
                )

        @kernel_only(cache=False, fastmath=FASTMATH)
        @variant(theory)
        def step_rk4(W, nst):
            """One classical RK4 step (the ``"rk4"`` tableau, coefficients as literals), as
            :func:`step_rk6`."""
            rhs(W, Y0, K0, nst)
            for i in range(U(nst) * UL):
                W[YT + i] = W[Y0 + i] + 0.5 * W[HH + i] * W[K0 + i]
            rhs(W, YT, K1, nst)
            for i in range(U(nst) * UL):
                W[YT + i] = W[Y0 + i] + 0.5 * W[HH + i] * W[K1 + i]
            rhs(W, YT, K2, nst)
            for i in range(U(nst) * UL):
                W[YT + i] = W[Y0 + i] + W[HH + i] * W[K2 + i]
            rhs(W, YT, K3, nst)
            for i in range(U(nst) * UL):
                W[Y0 + i] += W[HH + i] / 6.0 * (W[K0 + i] + 2.0 * (W[K1 + i] + W[K2 + i]) + W[K3 + i])

        return step_rk6, step_rk4

    step_rk6, step_rk4 = make_steps(rhs, "kirchhoff")
    step_rk6_shear, step_rk4_shear = make_steps(rhs_shear, "shear")

    def make_work():
        """Scratch of :func:`integrate_chains`: the flat buffer, λ and r0 as (component, lane)."""
        return np.zeros(_ROWS * lanes), np.zeros((6, lanes)), np.zeros((3, lanes))

    def entry(integrator, shear, compile=True):
        """The chain integrator of one method (``"rk6"``, ``"rk4"``) and rod theory (``shear``) as a
        C callback (``numba.cfunc``, cached) on the arrays' data pointers, reached through
        :func:`integrate_chains`.  Only that method's step (of that rod theory) is compiled:
        ``method`` is a closure constant, numba prunes the other branches before typing.

        The steps are reached as the module globals ``_STEPS_*`` (the six-lane ones), not as
        closure variables: numba keys a cached function on its closure variables' pickles, and a
        dispatcher pickles with a per-process id — a closure holding one would miss the cache in
        every new process (tested: a second process compiles nothing).  ``compile=False``: the
        Python function, not compiled (:mod:`elastokin.models.nonlinear.prepare` asks the cache)."""
        method = ("rk6", "rk4").index(integrator) + (2 if shear else 0)
        sheared = (True,) if shear else ()

        @variant(f"{integrator}_shear" if shear else integrator)  # one symbol per variant (_kernels.variant)
        def integrate_lanes(r0p, R0p, lamp, segp, stepsp, Yp, Wp, L2p, P2p, stressp, ncol, want_stress):
            """Integrate every chain from its lower clamp to its upper end (all chains in lock-step).

            Arguments (the data pointers of C-contiguous arrays, as :func:`integrate_chains` passes them):

            r0 : (lanes, 3)
                Lower clamp positions (slider at ``s``), base frame, mm.
            R0 : (lanes, 3, 3)
                Lower clamp section frames (``d3`` along the home leg axis).
            lam : (lanes, 6)
                Per chain ``(n, m0)``: force (N) and moment at the lower clamp (N·mm), base frame.
            seg : (lanes, 3, N_SEG_PROPS)
                Per chain and segment: length (mm), EA (N), EI (N·mm²), GJ (N·mm²), radius (mm),
                κGA (N, the shear variant only).
            steps : (3,) int64
                Runge–Kutta steps per segment (equal steps; a step always ends at a segment end).
            Y : (N_STATE, lanes)
                Output: states at the upper ends (see module docstring).
            W, L2, P2
                Scratch from ``make_work``.
            stress : (lanes, 2)
                Output (when ``want_stress``): max von Mises stress (MPa) over the step nodes of
                the lower and upper flexures.
            ncol : int64
                ``STATE_ONLY`` (0) or ``WITH_TANGENT`` (6: state and the variations w.r.t. ``(n, m0)``).
            want_stress : int64
                Track the flexure stresses (1) or not (0).
            """
            r0 = carray(r0p, (lanes, 3), np.float64)
            R0 = carray(R0p, (lanes, 3, 3), np.float64)
            lam = carray(lamp, (lanes, 6), np.float64)
            seg = carray(segp, (lanes, 3, N_SEG_PROPS), np.float64)
            steps = carray(stepsp, (3,), np.int64)
            Y = carray(Yp, (N_STATE, lanes), np.float64)
            W = carray(Wp, (_ROWS * lanes,), np.float64)
            L2 = carray(L2p, (6, lanes), np.float64)
            P2 = carray(P2p, (3, lanes), np.float64)
            stress = carray(stressp, (lanes, 2), np.float64)
            nst = 12 + 6 * ncol  # rows integrated
            for c in range(UL):
                for a in range(U(6)):
                    W[LAM + a * UL + c] = lam[c, a]
                    L2[a, c] = lam[c, a]
                for a in range(U(3)):
                    W[P0 + a * UL + c] = r0[c, a]
                    P2[a, c] = r0[c, a]
                    W[Y0 + a * UL + c] = r0[c, a]
                    for b in range(U(3)):
                        W[Y0 + (U(3) + U(3) * a + b) * UL + c] = R0[c, a, b]
            for i in range(U(12) * UL, U(N_STATE) * UL):
                W[Y0 + i] = 0.0
            for j in range(3):
                nsteps = steps[j]
                for c in range(UL):
                    h = seg[c, j, SEG_LENGTH] / nsteps
                    for a in range(U(N_STATE)):
                        W[HH + a * UL + c] = h
                    W[IEA + c] = 1.0 / seg[c, j, SEG_EA]
                    W[CB + c] = 1.0 / seg[c, j, SEG_EI]
                    W[CT + c] = 1.0 / seg[c, j, SEG_GJ]
                    if shear:
                        W[IGA + c] = 1.0 / seg[c, j, SEG_GA]
                sidx = 0 if j == 0 else (1 if j == 2 else -1)
                track = want_stress != 0 and sidx >= 0
                if track:
                    _track_stress(W, Y, L2, P2, seg, j, stress, sidx, np.True_, sheared)  # run-time bools
                for _ in range(nsteps):
                    if method == 0:  # closure constants: one branch compiled
                        _STEP_RK6(W, nst)
                    elif method == 1:
                        _STEP_RK4(W, nst)
                    elif method == 2:
                        _STEP_RK6_SHEAR(W, nst)
                    else:
                        _STEP_RK4_SHEAR(W, nst)
                    if track:
                        _track_stress(W, Y, L2, P2, seg, j, stress, sidx, np.False_, sheared)
            for a in range(U(N_STATE)):
                for c in range(UL):
                    Y[a, c] = W[Y0 + a * UL + c]

        if not compile:
            return integrate_lanes
        return cfunc(_ENTRY_SIGNATURE, cache=True, fastmath=FASTMATH)(integrate_lanes)

    return entry, make_work, (step_rk6, step_rk4, step_rk6_shear, step_rk4_shear)


@kernel_only()
def _track_stress(W, Y, L, P0, seg, j, stress, sidx, first, shear):
    """Fold the von Mises stress of the state in ``W`` (copied to ``Y``) into ``stress``
    (with ``shear = (True,)`` the larger of the outer-fibre value and :func:`_von_mises_shear`'s)."""
    lanes = Y.shape[1]
    for a in range(12):
        for c in range(lanes):
            Y[a, c] = W[(_ROW_Y + a) * lanes + c]
    for c in range(lanes):
        rad = seg[c, j, SEG_RADIUS]
        vm = _von_mises(Y, c, L, P0, math.pi * rad * rad, math.pi * rad * rad * rad / 4.0)
        if len(shear) == 1:
            vm = max(vm, _von_mises_shear(Y, c, L, P0, math.pi * rad * rad, math.pi * rad * rad * rad / 4.0))
        if first or vm > stress[c, sidx]:
            stress[c, sidx] = vm


#: C signature of the integrator's entry point: the data pointers of r0, R0, λ, seg, steps, Y,
#: the scratch (W, L2, P2) and stress, then ``ncol`` and ``want_stress`` (0/1).
_ENTRY_SIGNATURE = types.void(*([types.voidptr] * 10), types.int64, types.int64)

#: The six chains of one platform (the solvers' own path).
integrator_entry, make_work, _STEPS = _make_integrator(N_CHAINS)
#: The six-lane Runge–Kutta steps (globals of the entry points, see ``entry``).
_STEP_RK6, _STEP_RK4, _STEP_RK6_SHEAR, _STEP_RK4_SHEAR = _STEPS


@kernel_only(forceinline=True)
def closure(Y, c, P_target, R_target, ncol, g, J, MAt, A):
    """Closure residual of chain ``c`` at its upper end, and its derivatives.

    ``g = [r_tip − P_target ; vee(skew(R_tip R_targetᵀ))]`` (mm, rad).  With ``ncol = 6``
    also ``J = ∂g/∂(n, m0)`` (6×6) and ``MAt = ½(tr A·I − Aᵀ)`` (3×3, ``A = R_tip R_targetᵀ``),
    the derivative of the rotation residual w.r.t. a spatial rotation ``δφ`` of the target
    (``∂g_rot/∂φ = −MAt``).

    ``A`` (3×3) is scratch.  ``ncol``: ``STATE_ONLY`` or ``WITH_TANGENT`` (run-time values).
    Compiled once, inlined by LLVM at each call site (``forceinline``; numba's own
    ``inline="always"`` re-typed and re-lowered it at every call site: seconds of first-call
    compile time for no run time).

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
