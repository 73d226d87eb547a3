"""Closure residual of a chain at its upper end, and its derivatives (a chain kernel, :mod:`._rod`)."""

from __future__ import annotations

from ._kernels import kernel_only

#: Rows of the chain state ``Y`` (:mod:`._rod`): ``δr`` for column k at ``OFF_DR + 3k``, ``δθ`` at ``OFF_DT + 3k``.
OFF_DR = 12
OFF_DT = 30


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
