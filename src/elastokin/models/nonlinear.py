"""The geometrically nonlinear elastokinematic model: exact Kirchhoff rods, rigid platform.

Each chain (lower flexure, rod, upper flexure) is a geometrically exact, extensible
Euler–Bernoulli/Kirchhoff rod — axial stretch, bending and torsion, finite rotations, **no
shear** (as in the FEA references: OpenSees corotational ``elasticBeamColumn``, CalculiX B32R).
Its lower end is clamped to the slider at ``B_i + s_i e_i`` with the section normal along the
home leg axis; its upper end is clamped to the rigid platform at the upper joint, with the
same clamp orientation carried by the platform rotation.  Kernel: :mod:`._rod`.

Unknowns and equations
----------------------
Per chain: ``λ_i = (n_i, m0_i)`` the force and moment at the lower clamp (6), with the six
closure equations ``g_i = 0`` (the integrated upper end meets the platform clamp).  Platform:
six equilibrium equations ``Σ_i W_i(λ_i, s_i, q) + W_load(q) = 0``, exactly linear in λ.
Newton's method solves all 42 together; the six chain blocks are eliminated first
(``δλ_i = −J_i⁻¹(g_i + ∂g_i/∂(s_i, q)·δ)``), which is the per-chain tangent composed with
the platform equilibrium, leaving a 6×6 system in the primary unknowns:

* ``ik_mode="equilibrium"`` (default): primary unknowns ``s``; pose fixed.  The sliders are
  position-controlled and the platform free: ``s`` puts the platform's static equilibrium
  under the chains and the load exactly at the requested pose.
* ``ik_mode="free-sliders"`` (the paper's FEA definition): platform held at the pose, each
  slider free along its rail: per chain, 7 unknowns ``(λ_i, s_i)`` with ``g_i = 0`` and a
  zero rail force ``n_i · e_i = 0``.  The held platform carries a residual wrench
  (``extras["platform_wrench"]``); loads on the platform do not enter.
* forward: primary unknowns the pose ``q`` (platform position and a spatial rotation
  increment), ``s`` fixed.

Robustness: a pose is first tried by Newton from the start point; if Newton fails it is
approached by continuation — the pose (or inputs) and the load stepped from the start point
in 2, 4, 8, … sub-steps up to ``max_substeps``.  A batch is solved in order: a batch whose
consecutive poses are close (a trajectory) warm-starts each pose from the previous solution
(when that one converged and is nearer than home); a batch of scattered poses is first put in a
locality order (:func:`locality_order`, a Morton curve), so that its previous pose is a near
one too; a single pose, the first of a batch, one after a failure, one nearer home than its
predecessor, or one whose warm start fails starts from home (cold: unloaded, where λ = 0 is
exact).  :class:`Tracker` carries the warm start across calls (a servo loop, one pose per call).

Speed (docs/nonlinear.md, "Speed"): the six chains are integrated together (SIMD lanes,
:mod:`._rod`); Newton's first iteration from a start point is a *predictor* that costs no
integration — the start state's chains close on the start clamps, so the residual at the new
target is algebraic and the step with the stored factorisation is ``x + (dx/dq)·Δq`` (from
home: the linearised model).  Far from the start, *coarse* steps follow — Newton on the coarse
tangent grid (state and tangent on ``tangent_steps``) — until the correction is below
``COARSE_NEAR``; then chord steps (state-only integration, last factorisation, the 6×6
platform system re-assembled with the current moment arms) while they contract 1000× per
step, full Newton steps (the state, and the tangent on its coarse grid) otherwise.  The
converged answer is the fine residual's, whatever the path (tests: fast paths vs the cold
exact-Newton solve to 1e-9 mm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import ConfigError
from ..platform import Platform
from ..transforms import frame_along
from . import _rod
from ._kernels import lu_factor, lu_solve, rotation_from_angles
from ._rod import N_CHAINS, N_SEG_PROPS, N_STATE, closure, integrate_chains
from .base import KinematicModel

IK_MODES = ("equilibrium", "free-sliders")

#: Kernel status codes → model status strings.
OK, NOT_CONVERGED, SINGULAR, UNREACHABLE = 0, 1, 2, 3
_STATUS = {OK: "ok", NOT_CONVERGED: "not-converged", SINGULAR: "singular", UNREACHABLE: "unreachable"}
_MODE_EQ, _MODE_FREE, _MODE_FK = 0, 1, 2

#: A Jacobian whose smallest LU pivot, relative to its largest entry, is below this is singular.
SINGULAR_PIVOT = 1e-15
#: A chord step (frozen Jacobian) must shrink the correction at least this much, else refresh
#: (1e-3: fresh enough that two chord steps after the predictor usually converge along a
#: trajectory; 0.1 needed 6–8 steps, 0.01 five — docs/nonlinear.md).
CHORD_RATE = 0.001
#: A warm start begins with chord steps only when the new target is within this of the
#: previous one (mm, deg).
CHORD_REACH = 0.2
#: Inside a solve, chord steps only once the Newton correction is below this (mm).
CHORD_NEAR = 1e-3
#: A Newton correction larger than this (mm, or mm at the joints for rotations) is divergence.
MAX_STEP = 50.0
#: Kinds of Newton iteration (``how``): the predictor (no integration), a chord step (the state
#: integrated, the last factorisation), a full step (the state, and the tangent on its own grid,
#: refactorised) and a coarse step (state and tangent both on the tangent grid: Newton on the
#: coarse discretisation, for the first iterations from a far start point).
PREDICT, CHORD, FULL, COARSE = 0, 1, 2, 3
#: Coarse steps until the correction is below this (mm): the coarse iterate is then nearer the
#: coarse solution than that is to the fine one (≤ 7e-4 mm for rk6 (1, 1, 1) at ±6 mm/±3°),
#: and chord steps on the state close the gap at the coarse Jacobian's ≈ 2e-4 rate.
COARSE_NEAR = 1e-2
#: ``_verdict``: keep iterating.
CONTINUE = -1
#: Default Runge–Kutta steps per segment: lower flexure, rod, upper flexure (docs/nonlinear.md).
DEFAULT_STEPS = (6, 1, 6)
#: Default steps of the tangent (Newton Jacobian) integration, per integrator: a coarser grid
#: than the state's — the Jacobian only steers Newton (rk6 (1, 1, 1): ≤ 2e-4 relative error at
#: ±6 mm/±3°, so Newton still contracts ≥ 1000× a step), while the residual, and hence the
#: answer, is the state's (docs/nonlinear.md, "Speed").
DEFAULT_TANGENT_STEPS = {"rk6": (1, 1, 1), "rk4": (2, 1, 2)}


# -------------------------------------------------------------------------------------------
# small numba helpers
# -------------------------------------------------------------------------------------------
@njit(cache=True)
def _angles_from_rot(R, out):
    """Fixed-axis (rx, ry, rz) in degrees from ``R = Rz Ry Rx`` (|ry| < 90°)."""
    d = 180.0 / math.pi
    sy = -R[2, 0]
    sy = min(1.0, max(-1.0, sy))
    out[0] = math.atan2(R[2, 1], R[2, 2]) * d
    out[1] = math.asin(sy) * d
    out[2] = math.atan2(R[1, 0], R[0, 0]) * d


@njit(cache=True)
def _rotate_left(phi, R, tmp):
    """``R ← exp([φ]×) R`` (Rodrigues)."""
    th = math.sqrt(phi[0] ** 2 + phi[1] ** 2 + phi[2] ** 2)
    if th < 1e-300:
        return
    kx, ky, kz = phi[0] / th, phi[1] / th, phi[2] / th
    c, s = math.cos(th), math.sin(th)
    v = 1.0 - c
    E = np.empty((3, 3))
    E[0, 0] = c + kx * kx * v
    E[0, 1] = kx * ky * v - kz * s
    E[0, 2] = kx * kz * v + ky * s
    E[1, 0] = ky * kx * v + kz * s
    E[1, 1] = c + ky * ky * v
    E[1, 2] = ky * kz * v - kx * s
    E[2, 0] = kz * kx * v - ky * s
    E[2, 1] = kz * ky * v + kx * s
    E[2, 2] = c + kz * kz * v
    for a in range(3):
        for b in range(3):
            tmp[a, b] = E[a, 0] * R[0, b] + E[a, 1] * R[1, b] + E[a, 2] * R[2, b]
    for a in range(3):
        for b in range(3):
            R[a, b] = tmp[a, b]


@njit(cache=True, inline="always")
def _targets(i, t, Rp, p, home, R0, P, Rt, arm):
    """Upper clamp of chain i: position ``P = home + t + Rp p_i``, frame ``Rt = Rp R0_i``."""
    for a in range(3):
        arm[a] = Rp[a, 0] * p[i, 0] + Rp[a, 1] * p[i, 1] + Rp[a, 2] * p[i, 2]
        P[a] = home[a] + t[a] + arm[a]
        for b in range(3):
            Rt[a, b] = Rp[a, 0] * R0[i, 0, b] + Rp[a, 1] * R0[i, 1, b] + Rp[a, 2] * R0[i, 2, b]


@njit(cache=True)
def _equilibrium(lam, s, t, Rp, B, Edir, home, load, ls, Eres):
    """Net wrench on the platform at P, base frame (N, N·mm): chains plus ``ls`` × load.

    Chain i exerts ``[−n_i ; −(m0_i + (r0_i − P) × n_i)]`` (its base wrench carried to P:
    with no load along the chain the wrench is the same at every section).  ``load`` rows:
    0 the constant wrench at P (external + payload weight), 1 (force part) the payload
    weight, 2 (first 3) the payload centre of mass in the platform frame.
    """
    wconst = load[0]
    Fg = load[1]
    com = load[2]
    c0 = Rp[0, 0] * com[0] + Rp[0, 1] * com[1] + Rp[0, 2] * com[2]
    c1 = Rp[1, 0] * com[0] + Rp[1, 1] * com[1] + Rp[1, 2] * com[2]
    c2 = Rp[2, 0] * com[0] + Rp[2, 1] * com[1] + Rp[2, 2] * com[2]
    for a in range(6):
        Eres[a] = ls * wconst[a]
    Eres[3] += ls * (c1 * Fg[2] - c2 * Fg[1])
    Eres[4] += ls * (c2 * Fg[0] - c0 * Fg[2])
    Eres[5] += ls * (c0 * Fg[1] - c1 * Fg[0])
    for i in range(6):
        d0 = B[i, 0] + s[i] * Edir[i, 0] - home[0] - t[0]
        d1 = B[i, 1] + s[i] * Edir[i, 1] - home[1] - t[1]
        d2 = B[i, 2] + s[i] * Edir[i, 2] - home[2] - t[2]
        n0, n1, n2 = lam[i, 0], lam[i, 1], lam[i, 2]
        Eres[0] -= n0
        Eres[1] -= n1
        Eres[2] -= n2
        Eres[3] -= lam[i, 3] + d1 * n2 - d2 * n1
        Eres[4] -= lam[i, 4] + d2 * n0 - d0 * n2
        Eres[5] -= lam[i, 5] + d0 * n1 - d1 * n0
    emax = 0.0
    for a in range(6):
        emax = max(emax, abs(Eres[a]))
    return emax


@njit(cache=True, inline="always")
def _nanmax(a, b):
    """max(a, b) that propagates NaN (Python's max drops a NaN second argument)."""
    return b if not (b <= a) else a


@njit(cache=True, inline="always")
def _cross_into(a, b, out, sign):
    out[0] += sign * (a[1] * b[2] - a[2] * b[1])
    out[1] += sign * (a[2] * b[0] - a[0] * b[2])
    out[2] += sign * (a[0] * b[1] - a[1] * b[0])


@njit(cache=True)
def _make_ws():
    return (
        np.zeros((N_STATE, N_CHAINS)),  # 0 Y: chain states at the upper ends (lanes = chains)
        _rod.make_work(),  # 1 integrator scratch
        np.zeros((N_CHAINS, 2)),  # 2 stress
        np.zeros(6),  # 3 g
        np.zeros((6, 6)),  # 4 J (scratch)
        np.zeros((3, 3)),  # 5 MAt
        np.zeros(7, dtype=np.int64),  # 6 piv (platform H)
        np.zeros((6, 6)),  # 7 U (per chain J^-1 g)
        np.zeros((6, 6, 6)),  # 8 V (per chain J^-1 G, or J^-1 c in column 0)
        np.zeros((7, 7)),  # 9 H
        np.zeros(7),  # 10 rhs
        np.zeros((6, 3)),  # 11 P: upper clamp positions
        np.zeros((6, 3, 3)),  # 12 Rt: upper clamp frames
        np.zeros((6, 3)),  # 13 r0: lower clamp positions
        np.zeros(6),  # 14 Eres
        np.zeros((6, 3)),  # 15 arm: R_platform p_i
        np.zeros((3, 3)),  # 16 tmp
        np.zeros((6, 6, 6)),  # 17 JLU: per-chain LU factors of ∂g_i/∂λ_i (kept for chord steps)
        np.zeros((6, 6), dtype=np.int64),  # 18 JPIV
        np.zeros((6, 7, 7)),  # 19 F7: per-chain 7×7 LU factors (free-sliders)
        np.zeros((6, 7), dtype=np.int64),  # 20 F7PIV
        np.zeros(2, dtype=np.int64),  # 21 flags: [0] factorised Jacobian valid, [1] tips valid
        np.zeros((12, N_CHAINS)),  # 22 tips: (r, R) of the upper ends of the current state
        np.zeros((6, 3)),  # 23 tip_r0: the lower clamps those tips were integrated from
        np.zeros((3, 3)),  # 24 scratch of closure
        np.zeros((4, 3)),  # 25 scratch vectors
        np.zeros((6, 6)),  # 26 G = ∂g_i/∂q (forward)
        np.zeros((N_STATE, N_CHAINS)),  # 27 Y of the tangent integration (its own grid, tsteps)
    )


@njit(cache=True, inline="always")
def _evaluate(s, t, Rp, lam, geo, ws, how):
    """Clamp targets of the state (s, t, Rp), and the chains' upper ends in ``ws[0]``.

    ``how``: ``FULL`` the state, and the tangent on its grid (``ws[27]``); ``CHORD`` the state
    only; ``COARSE`` state and tangent on the tangent grid (both ``ws[0]`` and ``ws[27]``);
    −1 targets only; ``PREDICT`` no integration — the *predictor*:
    the upper ends are those of the last converged state (``ws[22]``, where the chains closed
    on their clamps), translated with their lower clamps (λ unchanged, a chain's shape does
    not depend on where its lower clamp is), so the closure residual at a new target costs
    no integration and a Newton step from it with the stored factorisation is the first-order
    predictor ``x + (dx/dq) Δq``.
    """
    B, Edir, p, home, R0, seg, steps, prad, tsteps, rkb = geo
    Y, P, Rt, r0, arm = ws[0], ws[11], ws[12], ws[13], ws[15]
    for i in range(6):
        _targets(i, t, Rp, p, home, R0, P[i], Rt[i], arm[i])
        for a in range(3):
            r0[i, a] = B[i, a] + s[i] * Edir[i, a]
    if how < 0:
        return
    if how == 0:
        tips, tip_r0 = ws[22], ws[23]
        for c in range(N_CHAINS):
            for a in range(3):
                Y[a, c] = tips[a, c] + r0[c, a] - tip_r0[c, a]
            for a in range(3, 12):
                Y[a, c] = tips[a, c]
    elif how == COARSE:
        integrate_chains(r0, R0, lam, seg, tsteps, 6, ws[27], ws[1], ws[2], rkb)
        Y[:, :] = ws[27]
    elif how == CHORD or not _same_steps(steps, tsteps):
        integrate_chains(r0, R0, lam, seg, steps, 0, Y, ws[1], ws[2], rkb)
        if how == FULL:
            integrate_chains(r0, R0, lam, seg, tsteps, 6, ws[27], ws[1], ws[2], rkb)
    else:
        integrate_chains(r0, R0, lam, seg, steps, 6, Y, ws[1], ws[2], rkb)
        ws[27][:] = Y


@njit(cache=True)
def _same_steps(a, b):
    return a[0] == b[0] and a[1] == b[1] and a[2] == b[2]


@njit(cache=True, inline="always")
def _closure_tangent(Y, Yt, i, P, Rt, g, J, MAt, A):
    """Closure residual ``g`` of chain ``i`` from the state ``Y``, its Jacobian ``J`` and
    ``MAt`` from the tangent integration ``Yt``; returns ``max |g|``.  (Arrays, not the
    workspace tuple: passing that to a call costs ≈ 0.2 µs in reference counting.)"""
    closure(Yt, i, P, Rt, 6, g, J, MAt, A)
    return closure(Y, i, P, Rt, 0, g, J, MAt, A)


@njit(cache=True)
def _remember(s, geo, ws):
    """The state just converged closes every chain on its clamp: keep those as its tips."""
    B, Edir = geo[0], geo[1]
    P, Rt, tips, tip_r0 = ws[11], ws[12], ws[22], ws[23]
    for c in range(N_CHAINS):
        for a in range(3):
            tips[a, c] = P[c, a]
            tip_r0[c, a] = B[c, a] + s[c] * Edir[c, a]
            for b in range(3):
                tips[3 + 3 * a + b, c] = Rt[c, a, b]
    ws[21][1] = 1


@njit(cache=True)
def _home_state(s, t, Rp, lam, geo, ws, home_jac):
    """Reset to home (unloaded, λ = 0 exact) with the home Jacobian factorised in ``home_jac``."""
    s[:] = 0.0
    t[:] = 0.0
    Rp[:, :] = 0.0
    for a in range(3):
        Rp[a, a] = 1.0
    lam[:, :] = 0.0
    JLU, JPIV, V, H, piv, F7, F7PIV = home_jac
    ws[17][:] = JLU
    ws[18][:] = JPIV
    ws[8][:] = V
    ws[9][:] = H
    ws[6][:] = piv
    ws[19][:] = F7
    ws[20][:] = F7PIV
    ws[21][0] = 1
    _evaluate(s, t, Rp, lam, geo, ws, -1)  # the home clamps: where the straight chains end
    _remember(s, geo, ws)


@njit(cache=True)
def home_jacobian(mode, geo, load, tol):
    """The factorised Jacobian at home (λ = 0, s = 0, pose 0) of ``mode``'s Newton iteration."""
    ws = _make_ws()
    s = np.zeros(6)
    t = np.zeros(3)
    Rp = np.eye(3)
    lam = np.zeros((6, 6))
    # one iteration, not near: as run-time values, so that numba compiles the Newton kernels
    # once, for the types _solve_point calls them with (literal arguments are a specialisation)
    one = ws[21].shape[0] - 1
    near = one < 0
    if mode == _MODE_FK:
        _newton_forward(s, t, Rp, lam, 1.0, geo, load, tol, one, near, ws)
    elif mode == _MODE_EQ:
        _newton_equilibrium_ik(t, Rp, s, lam, 1.0, geo, load, tol, one, near, ws)
    else:
        _newton_free_sliders(t, Rp, s, lam, geo, tol, one, near, ws)
    return (ws[17].copy(), ws[18].copy(), ws[8].copy(), ws[9].copy(), ws[6].copy(), ws[19].copy(),
            ws[20].copy())


@njit(cache=True)
def _assemble_equilibrium_ik(H, V, lam, r0, home, t, Edir, scratch):
    """``H = ∂E/∂s`` with the chains eliminated: column i is ``∂E/∂s_i − D_i J_i⁻¹ c_i``.

    ``V[i, 0] = J_i⁻¹ c_i``, ``D_i x = −[x_n ; d_i × x_n + x_m]``, ``d_i = r0_i − P``.
    """
    col = scratch[0]
    d = scratch[1]
    for i in range(6):
        v = V[i, 0]
        for a in range(3):
            d[a] = r0[i, a] - home[a] - t[a]
        col[:] = 0.0
        _cross_into(d, v[0:3], col, 1.0)
        _cross_into(Edir[i], lam[i, 0:3], col, -1.0)
        for a in range(3):
            H[a, i] = v[a]
            H[3 + a, i] = col[a] + v[3 + a]


@njit(cache=True)
def _assemble_forward(H, V, lam, r0, home, t, Rp, load, ls, scratch):
    """``H = ∂E/∂q`` with the chains eliminated: ``K − Σ D_i J_i⁻¹ G_i``, ``V[i] = J_i⁻¹ G_i``.

    ``K``: ``−Σ[n_i]×`` on the translation, ``ls [Fg]×[Rp c]×`` on the rotation.
    """
    Fg = load[1]
    com = load[2]
    c = scratch[0]
    d = scratch[1]
    col = scratch[2]
    for a in range(6):
        for b in range(6):
            H[a, b] = 0.0
    for a in range(3):
        c[a] = Rp[a, 0] * com[0] + Rp[a, 1] * com[1] + Rp[a, 2] * com[2]
    fc = Fg[0] * c[0] + Fg[1] * c[1] + Fg[2] * c[2]  # [F][c] = c Fᵀ − (F·c) I
    for a in range(3):
        for b in range(3):
            H[3 + a, 3 + b] = ls * (c[a] * Fg[b] - (fc if a == b else 0.0))
    for i in range(6):
        n0, n1, n2 = lam[i, 0], lam[i, 1], lam[i, 2]
        H[3, 1] += n2
        H[3, 2] -= n1
        H[4, 0] -= n2
        H[4, 2] += n0
        H[5, 0] += n1
        H[5, 1] -= n0
        for a in range(3):
            d[a] = r0[i, a] - home[a] - t[a]
        for b in range(6):
            v = V[i, b]
            # K −= D V_b  →  K[:, b] += [v_n ; d × v_n + v_m]
            col[:] = 0.0
            _cross_into(d, v[0:3], col, 1.0)
            for a in range(3):
                H[a, b] += v[a]
                H[3 + a, b] += col[a] + v[3 + a]


# -------------------------------------------------------------------------------------------
# Newton solvers (one point, fixed load scale)
# -------------------------------------------------------------------------------------------
@njit(cache=True)
def _chord_converged(how, last, step, prev, gmax, tol):
    """Two chord steps in a row contracting at ``θ = step/prev``: the error left after this
    step, ``θ/(1 − θ)·step``, and the residual left, ``θ·gmax``, are both below ``tol``
    (the usual test of a linearly convergent iteration; it saves the step that would only
    confirm it)."""
    if how != CHORD or last != CHORD:
        return False
    theta = step / prev
    return theta < CHORD_RATE and theta / (1.0 - theta) * step <= tol and theta * gmax <= tol


@njit(cache=True)
def _first_kind(flags, near, coarse):
    """Kind of a solve's first iteration: the predictor when the workspace holds a factorisation
    and the tips of the start state, else a chord step (``near``), a coarse or a full step."""
    if flags[0] == 1 and flags[1] == 1:
        return PREDICT
    if flags[0] == 1 and near:
        return CHORD
    return COARSE if coarse else FULL


@njit(cache=True)
def _verdict(how, last, it, step, prev, gmax, tol, s, geo, ws):
    """After an iteration with correction ``step`` and closure residual ``gmax`` (before it):
    ``OK`` (the converged state's tips kept for the next predictor), ``NOT_CONVERGED``
    (diverging; the factorisation dropped) or ``CONTINUE``.  Only the fine discretisation's
    residual can converge (``CHORD``, ``FULL``)."""
    verdict = CONTINUE
    fine = how == CHORD or how == FULL
    if not (step < MAX_STEP):
        verdict = NOT_CONVERGED
    elif fine and (step <= tol and gmax <= tol or _chord_converged(how, last, step, prev, gmax, tol)):
        verdict = OK
        _remember(s, geo, ws)  # the tips closed on the clamps before this (small) update
    elif how >= FULL and it >= 6 and step > prev:
        verdict = NOT_CONVERGED
    if verdict != CONTINUE:
        ws[21][0] = 1 if verdict == OK else 0
    return verdict


@njit(cache=True)
def _next_kind(how, last, step, prev, near, coarse):
    """Kind of the next iteration: coarse steps while far (``COARSE_NEAR``), then chord steps
    while they contract by ``CHORD_RATE`` (after a predictor only when ``near``, after a
    refresh once the correction is below ``CHORD_NEAR``), full steps otherwise."""
    if how == PREDICT:
        return CHORD if near else (COARSE if coarse else FULL)
    if coarse and step >= COARSE_NEAR:
        return COARSE
    if how == COARSE:
        return CHORD
    if step < CHORD_NEAR and (how == FULL or last == COARSE or step < CHORD_RATE * prev):
        return CHORD
    return FULL


@njit(cache=True)
def _newton_equilibrium_ik(t, Rp, s, lam, ls, geo, load, tol, maxit, near, ws):
    """Sliders ``s`` and chain wrenches λ putting the free platform in equilibrium at (t, Rp).

    Newton with the chain blocks eliminated.  Iteration 1 is the predictor (no integration,
    see :func:`_evaluate`) when ws holds a factorisation and the tips of the current state;
    unless the target is ``near`` the current state's, coarse steps follow (Newton on the
    tangent grid) while the correction is above ``COARSE_NEAR``; then chord steps (state-only
    integration, the last factorisation) while they contract by ``CHORD_RATE`` or better, and
    full steps (the state, and the tangent on its grid, refactorised) otherwise
    (:func:`_next_kind`).  Converged when the correction and the fine closure residual are
    below ``tol``, or their estimates after a contracting chord step are (:func:`_verdict`).
    """
    B, Edir, p, home, R0, seg, steps, prad, tsteps, rkb = geo
    Y, g, J, MAt, piv, U, V, H, rhs = ws[0], ws[3], ws[4], ws[5], ws[6], ws[7], ws[8], ws[9], ws[10]
    P, Rt, r0, Eres, JLU, JPIV, flags = ws[11], ws[12], ws[13], ws[14], ws[17], ws[18], ws[21]
    prev = np.inf
    last = -1
    dvec = ws[25][3]
    col = ws[25][2]
    coarse = not _same_steps(steps, tsteps)
    how = _first_kind(flags, near, coarse)
    flags[1] = 0
    for it in range(1, maxit + 1):
        _equilibrium(lam, s, t, Rp, B, Edir, home, load, ls, Eres)
        for a in range(6):
            rhs[a] = -Eres[a]
        _evaluate(s, t, Rp, lam, geo, ws, how)
        gmax = 0.0
        for i in range(6):
            for a in range(3):
                dvec[a] = r0[i, a] - home[a] - t[a]
            Ji = JLU[i]
            if how >= FULL:
                gmax = _nanmax(gmax, _closure_tangent(Y, ws[27], i, P[i], Rt[i], g, Ji, MAt, ws[24]))
                if lu_factor(Ji, JPIV[i], 6) < SINGULAR_PIVOT:
                    flags[0] = 0
                    return SINGULAR, it, np.inf
            else:
                gmax = _nanmax(gmax, closure(Y, i, P[i], Rt[i], 0, g, J, MAt, ws[24]))
            for a in range(6):
                U[i, a] = g[a]
            lu_solve(Ji, JPIV[i], U[i], 6)
            if how >= FULL:
                v = V[i, 0]
                for a in range(3):
                    v[a] = Edir[i, a]
                    v[3 + a] = 0.0
                lu_solve(Ji, JPIV[i], v, 6)
            # rhs += D_i J⁻¹ g_i
            col[:] = 0.0
            _cross_into(dvec, U[i, 0:3], col, 1.0)
            for a in range(3):
                rhs[a] -= U[i, a]
                rhs[3 + a] -= col[a] + U[i, 3 + a]
        # the 6×6 in s, with the chain blocks J⁻¹ c_i of the last refresh and the current
        # moment arms (the equilibrium is about P, which moves with the target)
        _assemble_equilibrium_ik(H, V, lam, r0, home, t, Edir, ws[25])
        if lu_factor(H, piv, 6) < SINGULAR_PIVOT:
            flags[0] = 0
            return SINGULAR, it, np.inf
        if how >= FULL:
            flags[0] = 1
        lu_solve(H, piv, rhs, 6)
        step = 0.0
        for i in range(6):
            ds = rhs[i]
            s[i] += ds
            if not (abs(ds) <= step):
                step = abs(ds)
            for a in range(6):
                lam[i, a] -= U[i, a] + V[i, 0, a] * ds
        verdict = _verdict(how, last, it, step, prev, gmax, tol, s, geo, ws)
        if verdict != CONTINUE:
            return verdict, it, step
        prev, last, how = step, how, _next_kind(how, last, step, prev, near, coarse)
    flags[0] = 0
    return NOT_CONVERGED, maxit, prev


@njit(cache=True)
def _newton_free_sliders(t, Rp, s, lam, geo, tol, maxit, near, ws):
    """Per chain: ``(λ_i, s_i)`` with the upper end at the held platform and zero rail force.

    Newton on 7 unknowns per chain, the six chains iterated together (one integration of all
    chains per iteration), with the predictor and chord steps of
    :func:`_newton_equilibrium_ik`.
    """
    B, Edir, p, home, R0, seg, steps, prad, tsteps, rkb = geo
    Y, g, J, MAt, rhs = ws[0], ws[3], ws[4], ws[5], ws[10]
    P, Rt, F7, F7PIV, flags = ws[11], ws[12], ws[19], ws[20], ws[21]
    prev = np.inf
    last = -1
    coarse = not _same_steps(steps, tsteps)
    how = _first_kind(flags, near, coarse)
    flags[1] = 0
    for it in range(1, maxit + 1):
        _evaluate(s, t, Rp, lam, geo, ws, how)
        gmax = 0.0
        step = 0.0
        for i in range(6):
            M = F7[i]
            if how >= FULL:
                gmax = _nanmax(gmax, _closure_tangent(Y, ws[27], i, P[i], Rt[i], g, J, MAt, ws[24]))
                for a in range(6):
                    for b in range(6):
                        M[a, b] = J[a, b]
                    M[a, 6] = 0.0
                for a in range(3):
                    M[a, 6] = Edir[i, a]  # ∂(r_tip)/∂s
                    M[6, a] = Edir[i, a]  # ∂(n·e)/∂n
                    M[6, 3 + a] = 0.0
                M[6, 6] = 0.0
                if lu_factor(M, F7PIV[i], 7) < SINGULAR_PIVOT:
                    flags[0] = 0
                    return SINGULAR, it, np.inf
            else:
                gmax = _nanmax(gmax, closure(Y, i, P[i], Rt[i], 0, g, J, MAt, ws[24]))
            for a in range(6):
                rhs[a] = -g[a]
            rhs[6] = -(lam[i, 0] * Edir[i, 0] + lam[i, 1] * Edir[i, 1] + lam[i, 2] * Edir[i, 2])
            lu_solve(M, F7PIV[i], rhs, 7)
            for a in range(6):
                lam[i, a] += rhs[a]
            s[i] += rhs[6]
            if not (abs(rhs[6]) <= step):
                step = abs(rhs[6])
        if how >= FULL:
            flags[0] = 1
        verdict = _verdict(how, last, it, step, prev, gmax, tol, s, geo, ws)
        if verdict != CONTINUE:
            return verdict, it, step
        prev, last, how = step, how, _next_kind(how, last, step, prev, near, coarse)
    flags[0] = 0
    return NOT_CONVERGED, maxit, prev


@njit(cache=True)
def _newton_forward(s, t, Rp, lam, ls, geo, load, tol, maxit, near, ws):
    """Platform pose (t, Rp) and chain wrenches λ in equilibrium for fixed sliders ``s``.

    Newton with the chain blocks eliminated; predictor and chord steps as in
    :func:`_newton_equilibrium_ik`.
    """
    B, Edir, p, home, R0, seg, steps, prad, tsteps, rkb = geo
    Y, g, J, MAt, piv, U, V, H, rhs = ws[0], ws[3], ws[4], ws[5], ws[6], ws[7], ws[8], ws[9], ws[10]
    P, Rt, r0, Eres, arm, tmp, JLU, JPIV, flags = ws[11], ws[12], ws[13], ws[14], ws[15], ws[16], ws[17], ws[18], ws[21]
    prev = np.inf
    last = -1
    dvec = ws[25][3]
    G = ws[26]
    col = ws[25][2]
    coarse = not _same_steps(steps, tsteps)
    how = _first_kind(flags, near, coarse)
    flags[1] = 0
    for it in range(1, maxit + 1):
        _equilibrium(lam, s, t, Rp, B, Edir, home, load, ls, Eres)
        for a in range(6):
            rhs[a] = -Eres[a]
        _evaluate(s, t, Rp, lam, geo, ws, how)
        gmax = 0.0
        for i in range(6):
            for a in range(3):
                dvec[a] = r0[i, a] - home[a] - t[a]
            Ji = JLU[i]
            if how >= FULL:
                gmax = _nanmax(gmax, _closure_tangent(Y, ws[27], i, P[i], Rt[i], g, Ji, MAt, ws[24]))
                if lu_factor(Ji, JPIV[i], 6) < SINGULAR_PIVOT:
                    flags[0] = 0
                    return SINGULAR, it, np.inf
                # G = ∂g/∂q = [[−I, [arm]×], [0, −MAt]]
                for a in range(6):
                    for b in range(6):
                        G[a, b] = 0.0
                for a in range(3):
                    G[a, a] = -1.0
                    for b in range(3):
                        G[3 + a, 3 + b] = -MAt[a, b]
                ai = arm[i]
                G[0, 4] = -ai[2]
                G[0, 5] = ai[1]
                G[1, 3] = ai[2]
                G[1, 5] = -ai[0]
                G[2, 3] = -ai[1]
                G[2, 4] = ai[0]
                for b in range(6):
                    v = V[i, b]
                    for a in range(6):
                        v[a] = G[a, b]
                    lu_solve(Ji, JPIV[i], v, 6)
            else:
                gmax = _nanmax(gmax, closure(Y, i, P[i], Rt[i], 0, g, J, MAt, ws[24]))
            for a in range(6):
                U[i, a] = g[a]
            lu_solve(Ji, JPIV[i], U[i], 6)
            col[:] = 0.0
            _cross_into(dvec, U[i, 0:3], col, 1.0)
            for a in range(3):
                rhs[a] -= U[i, a]
                rhs[3 + a] -= col[a] + U[i, 3 + a]
        # the 6×6 in the pose, with the chain blocks J⁻¹ G_i of the last refresh and the
        # current moment arms and chain forces
        _assemble_forward(H, V, lam, r0, home, t, Rp, load, ls, ws[25])
        if lu_factor(H, piv, 6) < SINGULAR_PIVOT:
            flags[0] = 0
            return SINGULAR, it, np.inf
        if how >= FULL:
            flags[0] = 1
        lu_solve(H, piv, rhs, 6)
        step = 0.0
        for a in range(3):
            t[a] += rhs[a]
            for v_ in (abs(rhs[a]), abs(rhs[3 + a]) * prad):
                if not (v_ <= step):
                    step = v_
        _rotate_left(rhs[3:6], Rp, tmp)
        for i in range(6):
            for a in range(6):
                acc = U[i, a]
                for b in range(6):
                    acc += V[i, b, a] * rhs[b]
                lam[i, a] -= acc
        verdict = _verdict(how, last, it, step, prev, gmax, tol, s, geo, ws)
        if verdict != CONTINUE:
            return verdict, it, step
        prev, last, how = step, how, _next_kind(how, last, step, prev, near, coarse)
    flags[0] = 0
    return NOT_CONVERGED, maxit, prev


# -------------------------------------------------------------------------------------------
# continuation and the batch driver
# -------------------------------------------------------------------------------------------
@njit(cache=True)
def _solve_point(mode, target, start, load0, cold, s, t, Rp, lam, geo, load, tol, maxit, maxsub, ws, home_jac):
    """Newton at ``target``; on failure, continuation from ``start`` in 2, 4, … sub-steps.

    ``start`` is the point (pose for IK, inputs for FK) at which the state (s, t, Rp, λ) is a
    solution under the load scale ``load0`` (``cold``: home, unloaded); pose/inputs and load
    are stepped together.
    """
    s_b = s.copy()
    t_b = t.copy()
    R_b = Rp.copy()
    l_b = lam.copy()
    tips_b = ws[22].copy()
    tip_r0_b = ws[23].copy()
    tips_ok = ws[21][1]
    x = np.empty(6)
    total = 0
    nsub = 1
    dist = 0.0
    for a in range(6):
        if not (abs(target[a] - start[a]) <= dist):
            dist = abs(target[a] - start[a])
    code = NOT_CONVERGED
    step = np.inf
    while nsub <= maxsub:
        if nsub > 1:
            s[:] = s_b
            t[:] = t_b
            Rp[:, :] = R_b
            lam[:, :] = l_b
            if cold:
                _home_state(s, t, Rp, lam, geo, ws, home_jac)
            else:
                ws[21][0] = 0
                ws[21][1] = tips_ok
                ws[22][:] = tips_b
                ws[23][:] = tip_r0_b
        near = dist / nsub <= CHORD_REACH
        ok = True
        for k in range(1, nsub + 1):
            frac = k / nsub
            for a in range(6):
                x[a] = start[a] + frac * (target[a] - start[a])
            ls = load0 + frac * (1.0 - load0)
            if mode == _MODE_FK:
                s[:] = x
                code, it, step = _newton_forward(s, t, Rp, lam, ls, geo, load, tol, maxit, near, ws)
            else:
                for a in range(3):
                    t[a] = x[a]
                rotation_from_angles(x[3:6], Rp)
                if mode == _MODE_EQ:
                    code, it, step = _newton_equilibrium_ik(t, Rp, s, lam, ls, geo, load, tol, maxit, near, ws)
                else:
                    code, it, step = _newton_free_sliders(t, Rp, s, lam, geo, tol, maxit, near, ws)
            total += it
            if code != OK:
                ok = False
                break
        if ok:
            return OK, total, nsub, step
        nsub *= 2
    return code, total, nsub // 2, step


@njit(cache=True)
def _postprocess(s, t, Rp, lam, ls, geo, load, ws, stress_out, rail_out, wrench_out):
    """Closure residual (mm, rad), flexure stresses, rail forces and the net platform wrench."""
    B, Edir, p, home, R0, seg, steps, prad, tsteps, rkb = geo
    Y, g, J, MAt, P, Rt, r0, Eres, arm = ws[0], ws[3], ws[4], ws[5], ws[11], ws[12], ws[13], ws[14], ws[15]
    stress = ws[2]
    for i in range(6):
        _targets(i, t, Rp, p, home, R0, P[i], Rt[i], arm[i])
        for a in range(3):
            r0[i, a] = B[i, a] + s[i] * Edir[i, a]
    integrate_chains(r0, R0, lam, seg, steps, 0, Y, ws[1], stress, rkb, True)
    gmax = 0.0
    for i in range(6):
        gmax = _nanmax(gmax, closure(Y, i, P[i], Rt[i], 0, g, J, MAt, ws[24]))
        stress_out[i, 0] = stress[i, 0]
        stress_out[i, 1] = stress[i, 1]
        rail_out[i] = lam[i, 0] * Edir[i, 0] + lam[i, 1] * Edir[i, 1] + lam[i, 2] * Edir[i, 2]
    _equilibrium(lam, s, t, Rp, B, Edir, home, load, ls, Eres)
    for a in range(6):
        wrench_out[a] = Eres[a]
    return gmax


@njit(cache=True)
def _reachable(pose, geo, R):
    """A straight leg (of the chain's length) reaches its platform joint from its rail line."""
    B, Edir, p, home, R0, seg = geo[0], geo[1], geo[2], geo[3], geo[4], geo[5]
    rotation_from_angles(pose[3:6], R)
    for i in range(6):
        length = 0.0
        for j in range(seg.shape[1]):
            length += seg[i, j, _rod.SEG_LENGTH]
        ww = 0.0
        we = 0.0
        for a in range(3):
            w = home[a] + pose[a] + R[a, 0] * p[i, 0] + R[a, 1] * p[i, 1] + R[a, 2] * p[i, 2] - B[i, a]
            ww += w * w
            we += w * Edir[i, a]
        if not (ww - we * we < length * length):
            return False
    return True


@njit(cache=True)
def make_state():
    """Solver state carried along a batch, or across calls by a :class:`Tracker`.

    ``(ws, s, t, Rp, lam, previous target, flags)`` — flags[0] = 1 when the state is the
    converged solution at the previous target.
    """
    return (_make_ws(), np.zeros(6), np.zeros(3), np.eye(3), np.zeros((6, 6)), np.zeros(6),
            np.zeros(1, dtype=np.int64))


@njit(cache=True)
def solve_batch(mode, targets, warm, post, geo, load, tol, maxit, maxsub, home_jac, state,
                values, codes, iters, subs, resid, stress, rail, wrench, lams):
    """Solve a flat batch in order; see :class:`NonlinearModel` for warm starts and continuation.

    ``post``: also compute the closure residual, flexure stresses and net platform wrench of
    each solution (one more integration); else ``resid`` is the last Newton correction and
    only ``values``, ``codes``, ``iters``, ``subs``, ``rail``, ``lams`` are written.
    """
    ws, s, t, Rp, lam, prev, have = state
    Edir = geo[1]
    n = targets.shape[0]
    zero = np.zeros(6)
    for k in range(n):
        if mode != _MODE_FK and not _reachable(targets[k], geo, ws[16]):
            codes[k] = UNREACHABLE
            have[0] = 0
            for a in range(6):
                values[k, a] = np.nan
            continue
        target = targets[k]
        code = NOT_CONVERGED
        total = 0
        nsub = 0
        near = False
        step = np.inf
        if warm and have[0] == 1:
            d_prev = 0.0
            d_home = 0.0
            for a in range(6):
                d_prev = max(d_prev, abs(target[a] - prev[a]))
                d_home = max(d_home, abs(target[a]))
            near = d_prev < d_home
        if near:
            code, total, nsub, step = _solve_point(mode, target, prev, 1.0, False, s, t, Rp, lam,
                                                   geo, load, tol, maxit, maxsub, ws, home_jac)
        if code != OK:
            _home_state(s, t, Rp, lam, geo, ws, home_jac)
            code, it, nsub, step = _solve_point(mode, target, zero, 0.0, True, s, t, Rp, lam,
                                                geo, load, tol, maxit, maxsub, ws, home_jac)
            total += it
        codes[k] = code
        iters[k] = total
        subs[k] = nsub
        if post:
            resid[k] = _postprocess(s, t, Rp, lam, 1.0, geo, load, ws, stress[k], rail[k], wrench[k])
        else:
            resid[k] = step
            for i in range(6):
                rail[k, i] = lam[i, 0] * Edir[i, 0] + lam[i, 1] * Edir[i, 1] + lam[i, 2] * Edir[i, 2]
        lams[k] = lam
        if mode == _MODE_FK:
            for a in range(3):
                values[k, a] = t[a]
            _angles_from_rot(Rp, values[k, 3:6])
        else:
            for a in range(6):
                values[k, a] = s[a]
        if code == OK:
            have[0] = 1
            prev[:] = target
        else:
            have[0] = 0
    return 0


@njit(cache=True)
def chain_solve(i, s_i, P, Rt, lam_i, geo, tol, maxit):
    """Newton on the six closure equations of chain ``i`` alone (the per-chain solution).

    The chain is integrated in every lane of :func:`integrate_chains` (lane 0 is read).

    Returns
    -------
    code, iterations, J (6×6, ∂g/∂λ at the solution), MAt (3×3), r0 (3,)
    """
    B, Edir, p, home, R0, seg, steps, prad, tsteps, rkb = geo
    ws = _make_ws()
    Y, g, J, MAt, piv = ws[0], ws[3], ws[4], ws[5], ws[6]
    r0 = np.empty((N_CHAINS, 3))
    R0i = np.empty((N_CHAINS, 3, 3))
    segi = np.empty((N_CHAINS, seg.shape[1], seg.shape[2]))
    lams = np.empty((N_CHAINS, 6))
    for c in range(N_CHAINS):
        for a in range(3):
            r0[c, a] = B[i, a] + s_i * Edir[i, a]
        R0i[c] = R0[i]
        segi[c] = seg[i]
    Jout = np.zeros((6, 6))
    code = NOT_CONVERGED
    it = 0
    for it in range(1, maxit + 1):
        for c in range(N_CHAINS):
            lams[c] = lam_i
        integrate_chains(r0, R0i, lams, segi, steps, 6, Y, ws[1], ws[2], rkb)
        gmax = closure(Y, 0, P, Rt, 6, g, J, MAt, ws[24])
        Jout[:, :] = J
        if lu_factor(J, piv, 6) < SINGULAR_PIVOT:
            code = SINGULAR
            break
        for a in range(6):
            g[a] = -g[a]
        lu_solve(J, piv, g, 6)
        step = 0.0
        for a in range(6):
            lam_i[a] += g[a]
            step = max(step, abs(g[a]))
        if gmax <= tol and step <= 1e3 * tol:
            code = OK
            break
    return code, it, Jout, MAt.copy(), r0[0].copy()


def locality_order(points, bits: int = 4):
    """A solving order for a batch of scattered points (poses or inputs), or None to keep theirs.

    The Morton (Z-order) curve through a ``2**bits`` grid on the batch's bounding box (each
    column scaled to its range): consecutive points along it are mostly near each other, so
    each warm-starts from a near solution — on 10⁴ uniform poses within ±6 mm/±3° the median
    step between consecutive poses falls from 6.5 to 1.8 mm and equilibrium IK runs 1.3× faster.
    The given order is kept when it is already at least as local (a trajectory): the sum of the
    scaled steps is compared.  The answer does not depend on the order (it is the residual's;
    tests compare orders to 1e-9 mm).

    Parameters
    ----------
    points : ndarray, shape (n, d)

    Returns
    -------
    ndarray of int, shape (n,), or None
    """
    n, d = points.shape
    if n < 3:
        return None
    lo = points.min(axis=0)
    span = points.max(axis=0) - lo
    span[span == 0.0] = 1.0
    unit = (points - lo) / span
    given = np.abs(np.diff(unit, axis=0)).max(axis=1).sum()
    cells = np.minimum((unit * (1 << bits)).astype(np.int64), (1 << bits) - 1)
    key = np.zeros(n, dtype=np.int64)
    for b in range(bits - 1, -1, -1):
        for c in range(d):
            key = (key << 1) | ((cells[:, c] >> b) & 1)
    order = np.argsort(key, kind="stable")
    along = np.abs(np.diff(unit[order], axis=0)).max(axis=1).sum()
    return order if along < given else None


# -------------------------------------------------------------------------------------------
# the model
# -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ChainSolution:
    """One chain solved for a slider position and an upper-joint pose.

    Attributes
    ----------
    wrench : ndarray, shape (6,)
        Wrench the chain exerts on the platform at its upper joint, base axes, N and N·mm.
    tangent : ndarray, shape (6, 6)
        ``∂wrench/∂(δP, δφ)``: the upper joint moved by ``δP`` (mm) and rotated by the small
        spatial rotation ``δφ`` (rad), slider fixed.  N/mm, N/rad, N·mm/mm, N·mm/rad.
    d_wrench_ds : ndarray, shape (6,)
        ``∂wrench/∂s`` (N/mm, N·mm/mm), upper joint fixed.
    base_wrench : ndarray, shape (6,)
        ``(n, m0)``: force and moment the chain exerts on the slider at the lower clamp.
    rail_force : float
        ``n · e``, N.
    iterations : int
    """

    wrench: np.ndarray
    tangent: np.ndarray
    d_wrench_ds: np.ndarray
    base_wrench: np.ndarray
    rail_force: float
    iterations: int


class NonlinearModel(KinematicModel):
    """Geometrically exact elastic chains (Kirchhoff rods) and a rigid platform.

    Parameters
    ----------
    platform : Platform
    ik_mode : {"equilibrium", "free-sliders"}
        ``"equilibrium"`` (default): sliders position-controlled, platform free — the inputs
        that put the platform's static equilibrium (under the chains and the load) exactly at
        the pose; the inverse of :meth:`forward`.  ``"free-sliders"``: the paper's FEA
        definition — platform held at the pose, each slider free along its rail (zero rail
        force); loads do not enter (the holder takes them).
    payload_mass : float
        kg (0: no payload).
    payload_com : array_like, shape (3,)
        Payload centre of mass, platform frame, mm from P.
    gravity : array_like, shape (3,)
        Gravitational acceleration acting on the payload, base frame, m/s² (default −z, 9.81).
    wrench : array_like, shape (6,)
        External wrench on the platform at P, base frame and fixed in it (a dead load):
        ``(fx, fy, fz, mx, my, mz)``, N and N·mm.
    steps : tuple of 3 int
        Runge–Kutta steps in the lower flexure, the rod and the upper flexure (default
        ``(6, 1, 6)`` with ``integrator="rk6"``: discretisation error below 10 nm
        in s at ±6 mm / ±3°; docs/nonlinear.md).
    tangent_steps : tuple of 3 int, optional
        Steps of the integration that gives Newton's Jacobian (the variational equations),
        default ``(1, 1, 1)`` for ``"rk6"``: coarser than ``steps``, as only the convergence
        rate depends on it, not the answer (capped at ``steps``; ``tangent_steps=steps`` is
        exact Newton).
    tolerance : float
        Newton stops when the correction of the primary unknowns (mm; rotations as mm at the
        joints) and every chain's closure residual (mm, rad) are below this — or, after two
        chord steps in a row, their estimates left after the step (from the contraction rate).
    max_iterations : int
        Newton iterations per solve (per chain in free-sliders mode) before a continuation
        is tried.
    max_substeps : int
        Largest number of continuation sub-steps (2, 4, … up to this) before a pose is
        reported ``"not-converged"``.
    warm_start : bool
        A batch whose consecutive poses are close (a trajectory) warm-starts each pose from the
        previous solution (when that is nearer than home); a single pose starts from home
        (cold).  Off: every pose starts from home.  Across calls: :meth:`tracker`.

    Notes
    -----
    ``extras`` of the results: ``flexure_stress`` (…, 6, 2) max von Mises stress in the lower
    and upper flexure of each leg, MPa; ``rail_force`` (…, 6) force the chain exerts on its
    slider along the rail (what the actuator holds), N, positive along ``direction``;
    ``platform_wrench`` (…, 6) net wrench of chains and load on the platform at P, base frame
    (≈ 0 for equilibrium IK and forward; for free-sliders IK the wrench the holder supplies);
    ``substeps`` (…) continuation sub-steps used (1 = plain Newton).
    ``residual`` is the largest chain-closure residual of the returned state (mm, and rad for
    the clamp orientation).  ``iterations`` counts the predictor (no integration) as one.

    :meth:`inverse` and :meth:`forward` return the values only (no stresses: one integration
    fewer per pose, and little Python around the kernel); :meth:`solve_inverse` /
    :meth:`solve_forward` add the diagnostics and extras.
    """

    name = "nonlinear"

    def __init__(
        self,
        platform: Platform,
        ik_mode: str = "equilibrium",
        *,
        payload_mass: float = 0.0,
        payload_com=(0.0, 0.0, 0.0),
        gravity=(0.0, 0.0, -9.81),
        wrench=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        steps=DEFAULT_STEPS,
        integrator: str = "rk6",
        tangent_steps=None,
        tolerance: float = 1e-10,
        max_iterations: int = 20,
        max_substeps: int = 64,
        warm_start: bool = True,
    ):
        super().__init__(platform)
        if ik_mode not in IK_MODES:
            raise ConfigError(f"ik_mode must be one of {', '.join(map(repr, IK_MODES))}, got {ik_mode!r}")
        self.ik_mode = ik_mode
        self.payload_mass = float(payload_mass)
        if not self.payload_mass >= 0.0:
            raise ConfigError(f"payload_mass must be >= 0 kg, got {payload_mass!r}")
        self.payload_com = _vec(payload_com, 3, "payload_com (mm)")
        self.gravity = _vec(gravity, 3, "gravity (m/s^2)")
        self.wrench = _vec(wrench, 6, "wrench (N, N·mm)")
        steps = tuple(int(k) for k in steps)
        if len(steps) != 3 or min(steps) < 1:
            raise ConfigError(f"steps must be 3 positive integers (lower flexure, rod, upper flexure), got {steps!r}")
        self.steps = steps
        if integrator not in _rod.TABLEAUX:
            raise ConfigError(f"integrator must be one of {', '.join(map(repr, _rod.TABLEAUX))}, got {integrator!r}")
        self.integrator = integrator
        self.tolerance = float(tolerance)
        if not self.tolerance > 0.0:
            raise ConfigError(f"tolerance must be positive, got {tolerance!r}")
        self.max_iterations = int(max_iterations)
        self.max_substeps = int(max_substeps)
        if self.max_iterations < 1 or self.max_substeps < 1:
            raise ConfigError("max_iterations and max_substeps must be >= 1")
        self.warm_start = bool(warm_start)
        if tangent_steps is None:
            tangent_steps = DEFAULT_TANGENT_STEPS[integrator]
        tangent_steps = tuple(int(k) for k in tangent_steps)
        if len(tangent_steps) != 3 or min(tangent_steps) < 1:
            raise ConfigError(f"tangent_steps must be 3 positive integers, got {tangent_steps!r}")
        self.tangent_steps = tuple(min(a, b) for a, b in zip(tangent_steps, steps))
        self._geo = _geometry(platform, steps, self.tangent_steps, integrator)
        self._load = self._load_table()
        self._home_jac = {}

    def __repr__(self) -> str:
        return f"NonlinearModel({self.platform.name!r}, ik_mode={self.ik_mode!r})"

    @property
    def has_load(self) -> bool:
        """True when a payload weight or an external wrench acts on the platform."""
        return bool(np.any(self._load[:2] != 0.0))

    def _load_table(self) -> np.ndarray:
        weight = self.payload_mass * self.gravity  # kg · m/s² = N
        table = np.zeros((3, 6))
        table[0] = self.wrench
        table[0, :3] += weight
        table[1, :3] = weight
        table[2, :3] = self.payload_com
        return table

    # -- solves --------------------------------------------------------------------------------
    def _home_jacobian(self, mode):
        """Factorised Newton Jacobian at home for ``mode`` (design-derived, computed once)."""
        jac = self._home_jac.get(mode)
        if jac is None:
            jac = self._home_jac[mode] = home_jacobian(mode, self._geo, self._load, self.tolerance)
        return jac

    def _run(self, mode, flat, post=True, state=None):
        n = flat.shape[0]
        values = np.empty((n, 6))
        codes = np.empty(n, dtype=np.int64)
        iters = np.empty(n, dtype=np.int64)
        subs = np.empty(n, dtype=np.int64)
        resid = np.empty(n)
        stress = np.zeros((n, 6, 2))
        rail = np.empty((n, 6))
        wrench = np.zeros((n, 6))
        lams = np.empty((n, 6, 6))
        out = values, codes, iters, subs, resid, stress, rail, wrench, lams
        # a fresh batch of scattered poses is solved in a locality order (each pose then
        # warm-starts from a near one); a Tracker's calls keep their order (its state is the
        # previous call's)
        order = locality_order(flat) if state is None and self.warm_start else None
        if order is not None:
            flat = flat[order]
            out = tuple(np.empty_like(a) for a in out)
        solve_batch(mode, np.ascontiguousarray(flat), self.warm_start, post, self._geo, self._load,
                    self.tolerance, self.max_iterations, self.max_substeps, self._home_jacobian(mode),
                    make_state() if state is None else state, *out)
        if order is not None:
            for mine, solved in zip((values, codes, iters, subs, resid, stress, rail, wrench, lams), out):
                mine[order] = solved
        return values, codes, iters, subs, resid, stress, rail, wrench, lams

    def _fast(self, mode, x, check_limits, state=None):
        """Values only (no stresses): the path of :meth:`inverse` / :meth:`forward`.

        Returns None when a pose failed or left the stroke (the caller re-solves with the
        full path, which names the failure).
        """
        a = np.asarray(x, dtype=float)
        if a.ndim == 0 or a.shape[-1] != 6 or not np.isfinite(a).all():
            return None
        flat = np.ascontiguousarray(a.reshape(-1, 6))
        values, codes, *_ = self._run(mode, flat, post=False, state=state)
        if codes.any():
            return None
        if check_limits:
            s = flat if mode == _MODE_FK else values
            strokes = self.platform.strokes
            if ((s < strokes[:, 0]) | (s > strokes[:, 1])).any():
                return None
        return values.reshape(a.shape)

    def inverse(self, poses, *, check_limits: bool = True) -> np.ndarray:
        """Actuator inputs (mm) for poses (mm, deg), shape like ``poses``; no stresses computed.

        A batch whose consecutive poses are close (a trajectory) warm-starts each pose from the
        previous solution; a single pose starts from home (cold).  To warm-start single poses
        across calls (a servo loop), use :meth:`tracker`.

        Raises
        ------
        UnreachablePoseError, LimitError, ConvergenceError, ConfigError
        """
        mode = _MODE_EQ if self.ik_mode == "equilibrium" else _MODE_FREE
        out = self._fast(mode, poses, check_limits)
        return super().inverse(poses, check_limits=check_limits) if out is None else out

    def forward(self, actuators, *, check_limits: bool = True) -> np.ndarray:
        """Equilibrium poses (mm, deg) for inputs (mm), shape like ``actuators``; no stresses.

        Warm starts as in :meth:`inverse`.

        Raises
        ------
        LimitError, ConvergenceError, ConfigError
        """
        out = self._fast(_MODE_FK, actuators, check_limits)
        return super().forward(actuators, check_limits=check_limits) if out is None else out

    def tracker(self) -> "Tracker":
        """A :class:`Tracker`: single poses (or chunks) along a trajectory, each warm-started
        from the previous call's solution."""
        return Tracker(self)

    def _pack(self, poses, actuators, codes, iters, subs, resid, stress, rail, wrench, what):
        status = np.array([_STATUS[int(c)] for c in codes], dtype=object)
        reason = np.full(codes.shape[0], "", dtype=object)
        for k in np.flatnonzero(codes != OK):
            reason[k] = self._reason(int(codes[k]), int(iters[k]), float(resid[k]), what)
        bad = codes != OK
        poses = poses.copy()
        actuators = actuators.copy()
        if what == "pose":
            actuators[bad] = np.nan
        else:
            poses[bad] = np.nan
        return dict(
            poses=poses,
            actuators=actuators,
            status=status,
            reason=reason,
            converged=~bad,
            iterations=iters,
            residual=resid,
            extras={"flexure_stress": stress, "rail_force": rail, "platform_wrench": wrench, "substeps": subs},
        )

    def _reason(self, code, iters, resid, what):
        if code == UNREACHABLE:
            return "a leg cannot reach its platform joint from its rail even straight (beyond the workspace)"
        if code == SINGULAR:
            return ("a chain or platform Jacobian is singular (smallest relative LU pivot below "
                    f"{SINGULAR_PIVOT:g}); the platform is at or near a singular configuration")
        return (f"Newton did not reach {self.tolerance:g} in {self.max_iterations} iterations, even with "
                f"continuation in up to {self.max_substeps} sub-steps from home ({iters} iterations in all, "
                f"closure residual {resid:.3g}); the {what} may be outside the elastic workspace or need "
                "more sub-steps")

    def _solve_inverse(self, poses):
        mode = _MODE_EQ if self.ik_mode == "equilibrium" else _MODE_FREE
        values, codes, iters, subs, resid, stress, rail, wrench, _ = self._run(mode, poses)
        return self._pack(poses, values, codes, iters, subs, resid, stress, rail, wrench, "pose")

    def _solve_forward(self, actuators):
        values, codes, iters, subs, resid, stress, rail, wrench, _ = self._run(_MODE_FK, actuators)
        return self._pack(values, actuators, codes, iters, subs, resid, stress, rail, wrench, "actuators")

    # -- shapes ------------------------------------------------------------------------------
    def centerlines(self, pose, actuators, points: int = 21) -> np.ndarray:
        """Deformed centreline of each chain for a pose and slider inputs, for drawing and checks.

        Each chain is solved for its base wrench (:meth:`solve_chain`), then its rod equations
        (``r' = (1 + n·d3/EA) d3``, ``R' = R [C⁻¹ Rᵀ m]×``, ``m = m0 + n × (r − r0)``) are
        integrated again with SciPy's adaptive ``solve_ivp`` (rtol 1e-10) — an integrator
        independent of the kernels', so the landing point of each curve on its upper joint is
        a check of both.

        Parameters
        ----------
        pose : array_like, shape (6,)
            mm and degrees.
        actuators : array_like, shape (6,)
            mm.
        points : int
            Points per segment (lower flexure, rod, upper flexure).

        Returns
        -------
        ndarray, shape (6, 3 * points, 3)
            Centreline points of each leg from the slider to the upper joint, base frame, mm.
        """
        from scipy.integrate import solve_ivp

        from ..transforms import rotation_matrix

        pose = np.asarray(pose, dtype=float)
        actuators = np.asarray(actuators, dtype=float)
        B, Edir, p, home, R0, seg = self._geo[:6]
        R_platform = rotation_matrix(pose[3:])
        out = np.empty((6, 3 * points, 3))
        for i in range(6):
            joint = home + pose[:3] + R_platform @ p[i]
            sol = self.solve_chain(i, actuators[i], joint, R_platform)
            n, m0 = sol.base_wrench[:3], sol.base_wrench[3:]
            r0 = B[i] + actuators[i] * Edir[i]
            state = np.r_[r0, R0[i].ravel()]
            k = 0
            for j in range(3):
                L, EA, EI, GJ = (seg[i, j, c] for c in (_rod.SEG_LENGTH, _rod.SEG_EA, _rod.SEG_EI, _rod.SEG_GJ))
                compliance = np.array([1.0 / EI, 1.0 / EI, 1.0 / GJ])

                def rhs(_, y, EA=EA, compliance=compliance):
                    r, R = y[:3], y[3:].reshape(3, 3)
                    m = m0 + np.cross(n, r - r0)
                    kappa = compliance * (R.T @ m)
                    dR = R @ _skew(kappa)
                    return np.r_[(1.0 + n @ R[:, 2] / EA) * R[:, 2], dR.ravel()]

                grid = np.linspace(0.0, L, points)
                res = solve_ivp(rhs, (0.0, L), state, t_eval=grid, rtol=1e-10, atol=1e-12, method="DOP853")
                out[i, k:k + points] = res.y[:3].T
                state = res.y[:, -1]
                k += points
        return out

    # -- the per-chain solution -------------------------------------------------------------
    def solve_chain(self, leg: int, s: float, joint_position, platform_rotation, *,
                    initial=None) -> ChainSolution:
        """Solve one chain for a slider position and an upper-joint pose (the chain's own problem).

        Newton on the six closure equations in ``λ = (n, m0)``; if it fails from ``initial``
        (default: unstressed), the upper joint is stepped from the chain's straight, unstressed
        configuration in 2, 4, … sub-steps (up to ``max_substeps``).

        Parameters
        ----------
        leg : int
            0-based leg index.
        s : float
            Slider position, mm from home.
        joint_position : array_like, shape (3,)
            Upper joint, base frame, mm.
        platform_rotation : array_like, shape (3, 3)
            Platform orientation (the upper clamp frame is ``R @ R0_i``).
        initial : array_like, shape (6,), optional
            Starting ``(n, m0)``, N and N·mm.

        Returns
        -------
        ChainSolution

        Raises
        ------
        ConvergenceError
        """
        from scipy.spatial.transform import Rotation

        from ..errors import ConvergenceError

        geo = self._geo
        leg = int(leg)
        P = np.array(joint_position, dtype=float)
        Rp = np.array(platform_rotation, dtype=float)
        maxit = 10 * self.max_iterations
        lam = np.zeros(6) if initial is None else np.array(initial, dtype=float)
        code, it, J, MAt, r0 = chain_solve(leg, float(s), P, Rp @ geo[4][leg], lam, geo, self.tolerance, maxit)
        total = it
        nsub = 2
        P0 = geo[0][leg] + float(s) * geo[1][leg] + geo[5][leg, :, _rod.SEG_LENGTH].sum() * self.platform.leg_axes[leg]
        rotvec = Rotation.from_matrix(Rp).as_rotvec()
        while code != OK and nsub <= self.max_substeps:
            lam = np.zeros(6)
            for k in range(1, nsub + 1):
                frac = k / nsub
                Rk = Rotation.from_rotvec(frac * rotvec).as_matrix()
                code, it, J, MAt, r0 = chain_solve(leg, float(s), P0 + frac * (P - P0), Rk @ geo[4][leg], lam, geo,
                                                   self.tolerance, maxit)
                total += it
                if code != OK:
                    break
            nsub *= 2
        if code != OK:
            raise ConvergenceError(f"chain {leg + 1} did not close ({_STATUS[code]}) in {total} iterations, "
                                   f"even with continuation in up to {self.max_substeps} sub-steps")
        it = total
        n, m0 = lam[:3], lam[3:]
        d = r0 - P
        wrench = -np.r_[n, m0 + np.cross(d, n)]
        # δλ = −J⁻¹ (G δq + c δs), G = [[−I, 0], [0, −MAt]] for the joint's own (δP, δφ)
        G = np.zeros((6, 6))
        G[:3, :3] = -np.eye(3)
        G[3:, 3:] = -MAt
        c = np.r_[geo[1][leg], 0.0, 0.0, 0.0]
        dlam_dq = -np.linalg.solve(J, G)
        dlam_ds = -np.linalg.solve(J, c)
        # wrench = −[n ; m0 + (r0 − P) × n]
        D = -np.block([[np.eye(3), np.zeros((3, 3))], [_skew(d), np.eye(3)]])
        tangent = D @ dlam_dq
        tangent[3:, :3] -= _skew(n)  # λ fixed: δ(−(r0 − P) × n) = δP × n = −[n]× δP
        dwds = D @ dlam_ds
        dwds[3:] += -np.cross(geo[1][leg], n)
        return ChainSolution(wrench=wrench, tangent=tangent, d_wrench_ds=dwds, base_wrench=lam.copy(),
                             rail_force=float(n @ geo[1][leg]), iterations=int(it))


class Tracker:
    """Follows a trajectory one call at a time, each call warm-started from the previous one.

    The explicit holder of the solver state between calls (the model itself keeps none): the
    last converged solution and the factorised Jacobian, per direction.  Each pose is solved
    from the previous call's solution when that is nearer than home (a first-order predictor
    ``x + (dx/dq)Δq`` costing no integration, then chord steps), else from home.  The answer
    is the model's: the residual defines it, to the model's ``tolerance``.

    >>> tr = model.tracker()
    >>> for pose in trajectory:           # servo loop
    ...     s = tr.inverse(pose)

    Parameters
    ----------
    model : NonlinearModel
    """

    def __init__(self, model: "NonlinearModel"):
        self.model = model
        self._state = {}

    def _get(self, mode):
        st = self._state.get(mode)
        if st is None:
            st = self._state[mode] = make_state()
        return st

    def reset(self) -> None:
        """Forget the previous solutions (the next call starts from home)."""
        self._state.clear()

    def inverse(self, poses, *, check_limits: bool = True) -> np.ndarray:
        """Actuator inputs (mm) for poses (mm, deg) shaped (..., 6), continuing the trajectory.

        Raises
        ------
        UnreachablePoseError, LimitError, ConvergenceError, ConfigError
        """
        m = self.model
        mode = _MODE_EQ if m.ik_mode == "equilibrium" else _MODE_FREE
        out = m._fast(mode, poses, check_limits, state=self._get(mode))
        if out is None:
            self._state.pop(mode, None)
            return m.inverse(poses, check_limits=check_limits)
        return out

    def forward(self, actuators, *, check_limits: bool = True) -> np.ndarray:
        """Equilibrium poses (mm, deg) for inputs (mm) shaped (..., 6), continuing the trajectory.

        Raises
        ------
        LimitError, ConvergenceError, ConfigError
        """
        m = self.model
        out = m._fast(_MODE_FK, actuators, check_limits, state=self._get(_MODE_FK))
        if out is None:
            self._state.pop(_MODE_FK, None)
            return m.forward(actuators, check_limits=check_limits)
        return out


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _vec(x, n, what):
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{what} must be {n} finite numbers, got {x!r}")
    return a


def _geometry(platform: Platform, steps, tangent_steps, integrator) -> tuple:
    """The constant arrays the kernels read (a tuple: numba takes it as one argument)."""
    B = np.ascontiguousarray(platform.base_joints, dtype=float)
    Edir = np.ascontiguousarray(platform.directions, dtype=float)
    p = np.ascontiguousarray(platform.platform_joints, dtype=float)
    home = np.ascontiguousarray(platform.home_position, dtype=float)
    R0 = np.ascontiguousarray(frame_along(platform.leg_axes))
    seg = np.zeros((6, 3, N_SEG_PROPS))
    # Home is unstressed by definition: the segments are scaled to the joint span at home
    # (the platform file closes the legs only to STRAIGHTNESS_TOLERANCE; the built-in to ~1e-7 mm).
    span = np.linalg.norm(platform.upper_joints_home - platform.base_joints, axis=1)
    for i, leg in enumerate(platform.legs):
        for j, sgm in enumerate(leg.segments):
            sec, mat = sgm.section, sgm.material
            seg[i, j, _rod.SEG_LENGTH] = sgm.length * span[i] / leg.length
            seg[i, j, _rod.SEG_EA] = mat.youngs_modulus * sec.area
            seg[i, j, _rod.SEG_EI] = mat.youngs_modulus * sec.second_moment
            seg[i, j, _rod.SEG_GJ] = mat.shear_modulus * sec.polar_moment
            seg[i, j, _rod.SEG_RADIUS] = sec.radius
    prad = float(np.linalg.norm(p, axis=1).max())
    rkb = _rod.TABLEAUX[integrator][1]
    return (B, Edir, p, home, R0, seg, np.asarray(steps, dtype=np.int64), prad,
            np.asarray(tangent_steps, dtype=np.int64), np.ascontiguousarray(rkb, dtype=float))
