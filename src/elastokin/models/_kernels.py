"""Small numba kernels shared by the models: pose rotations and LU on 6×6-sized systems.

LAPACK through ``np.linalg`` costs microseconds of call overhead per 6×6 solve and gives no
cheap singularity measure; these loops cost ≈ 0.2 µs and return the pivot ratio, which the
kernels use as their singularity test.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.core import cgutils, errors
from numba.extending import intrinsic

#: Floating-point contract of the kernels: fused multiply-add, reassociation (so the loops over
#: the chains vectorise) and reciprocals; NaN and infinity keep their IEEE meaning (the
#: solvers test for them).
FASTMATH = {"contract", "reassoc", "arcp", "nsz"}

_DEG = math.pi / 180.0


def kernel_only(**options):
    """``@njit(cache=True, **options)`` for a kernel called only from other kernels.

    It is compiled without the CPython and C entry points numba builds for every function:
    for a kernel taking the solver's workspace the argument-unboxing wrapper alone is ≈ 9× the
    kernel's own LLVM code (1170 against 140 lines for ``remember``), lowered, optimised and
    turned into machine code at its first call — ≈ 40 % of the nonlinear model's first-call
    compile time (docs/nonlinear.md, "First call").  Calling such a kernel from Python raises
    ``TypeError`` (without a wrapper numba's dispatcher would jump to a null entry point).
    """

    def decorate(func):
        disp = njit(**{"cache": True, **options, "no_cpython_wrapper": True, "no_cfunc_wrapper": True})(func)

        def add_overload(cres):
            # kept for kernels (they find it in ``overloads``), not entered in the C dispatch table
            # that Python calls use: a Python call then reaches ``_compile_for_args`` below
            disp.overloads[tuple(cres.signature.args)] = cres

        def refuse(*args, **kws):
            raise TypeError(
                f"{func.__module__}.{func.__qualname__} is compiled without a Python entry point "
                "(elastokin.models._kernels.kernel_only): call it from a numba kernel"
            )

        disp.add_overload = add_overload
        disp._compile_for_args = refuse
        return disp

    return decorate


def variant(suffix):
    """Name a kernel made by a factory after its variant (``__qualname__ + "_" + suffix``), before
    numba compiles it: numba's symbol names are the qualified name, a per-process counter and
    the argument types, so two variants with one name and signature, compiled by two processes
    (``nonlinear.prepare``'s children, or any two runs sharing the cache), could get the same
    symbol — and the JIT resolves a symbol by its name: a call would reach the other variant."""

    def rename(func):
        func.__qualname__ = f"{func.__qualname__}_{suffix}"
        func.__name__ = f"{func.__name__}_{suffix}"
        return func

    return rename


@njit(cache=True, no_cfunc_wrapper=True)
def rotation_from_angles(angles, R):
    """``R = Rz Ry Rx`` from fixed-axis angles (rx, ry, rz) in degrees, into R (3, 3).

    The kernel twin of :func:`elastokin.transforms.rotation_matrix` (tested against it).
    """
    cx, sx = math.cos(angles[0] * _DEG), math.sin(angles[0] * _DEG)
    cy, sy = math.cos(angles[1] * _DEG), math.sin(angles[1] * _DEG)
    cz, sz = math.cos(angles[2] * _DEG), math.sin(angles[2] * _DEG)
    R[0, 0] = cz * cy
    R[0, 1] = cz * sy * sx - sz * cx
    R[0, 2] = cz * sy * cx + sz * sx
    R[1, 0] = sz * cy
    R[1, 1] = sz * sy * sx + cz * cx
    R[1, 2] = sz * sy * cx - cz * sx
    R[2, 0] = -sy
    R[2, 1] = cy * sx
    R[2, 2] = cy * cx


@kernel_only()
def lu_factor(A, piv, n):
    """In-place LU with partial pivoting of ``A[:n, :n]``; returns the smallest |pivot| / max|A|."""
    amax = 0.0
    for i in range(n):
        for j in range(n):
            if abs(A[i, j]) > amax:
                amax = abs(A[i, j])
    if not amax > 0.0:
        return 0.0
    pmin = np.inf
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        if big / amax < pmin:
            pmin = big / amax
        if big == 0.0:
            return 0.0
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            f = A[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
    return pmin


@kernel_only()
def lu_solve(LU, piv, b, n):
    """Solve in place ``A x = b`` from :func:`lu_factor`'s output; ``b`` becomes ``x``."""
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(1, n):
        acc = b[i]
        for j in range(i):
            acc -= LU[i, j] * b[j]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= LU[i, j] * b[j]
        b[i] = acc / LU[i, i]


@kernel_only()
def angles_from_rotation(R, out):
    """Fixed-axis (rx, ry, rz) in degrees from ``R = Rz Ry Rx`` (|ry| < 90°), into out (3,).

    The inverse of :func:`rotation_from_angles` (``asin`` argument clipped to [−1, 1]).
    """
    d = 180.0 / math.pi
    sy = -R[2, 0]
    sy = min(1.0, max(-1.0, sy))
    out[0] = math.atan2(R[2, 1], R[2, 2]) * d
    out[1] = math.asin(sy) * d
    out[2] = math.atan2(R[1, 0], R[0, 0]) * d


@kernel_only()
def rotate_left(phi, R, tmp):
    """``R ← exp([φ]×) R`` (Rodrigues), φ (3,) a spatial rotation vector in rad; tmp (3, 3) scratch."""
    th = math.sqrt(phi[0] ** 2 + phi[1] ** 2 + phi[2] ** 2)
    if th < 1e-300:  # exp of a (numerically) zero rotation: R unchanged, and no 0/0 below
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


@intrinsic
def copy_into(typingctx, dst, src):
    """``dst[...] = src`` for C-contiguous arrays of the same dtype and size: one ``memcpy``.

    An intrinsic (code emitted into each caller, no kernel of its own to compile): numba
    compiles an array-to-array slice assignment with its broadcasting checks and their
    error-message formatting (≈ 10 % of the first-call compile), and a loop kernel once per
    array type (five: 1.0–1.4 s; docs/nonlinear.md, "First call").  Arrays of different sizes
    raise ``ValueError``.
    """
    for name, ty in (("dst", dst), ("src", src)):
        if not (isinstance(ty, types.Array) and ty.layout == "C"):
            raise errors.TypingError(f"copy_into: {name} must be a C-contiguous array, got {ty}")
    if dst.dtype != src.dtype:
        raise errors.TypingError(f"copy_into: dst and src must have the same dtype, got {dst.dtype} and {src.dtype}")

    def codegen(context, builder, signature, args):
        d = context.make_array(dst)(context, builder, args[0])
        s = context.make_array(src)(context, builder, args[1])
        with cgutils.if_unlikely(builder, builder.icmp_unsigned("!=", d.nitems, s.nitems)):
            context.call_conv.return_user_exc(builder, ValueError, ("copy_into: arrays of different sizes",))
        itemsize = context.get_constant(types.intp, context.get_abi_sizeof(context.get_data_type(dst.dtype)))
        cgutils.raw_memcpy(builder, d.data, s.data, d.nitems, itemsize)
        return context.get_dummy_value()

    return types.void(dst, src), codegen
