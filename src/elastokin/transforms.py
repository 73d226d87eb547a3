"""Spatial transforms: poses, rotations and the adjoint of the paper's eqs. (11)–(12).

Conventions (see ``docs/conventions.md``):

* A pose is ``(x, y, z, rx, ry, rz)``: the displacement of the platform point P
  from home in mm, and fixed-axis (extrinsic) rotations in degrees applied in
  the order x, then y, then z, i.e. ``R = Rz(rz) @ Ry(ry) @ Rx(rx)``, about P.
* 6-vectors are ``[translation, rotation]``: a small displacement
  ``d = [dx, dy, dz, θx, θy, θz]`` (mm, rad) and a wrench
  ``F = [fx, fy, fz, mx, my, mz]`` (N, N·mm).
* ``adjoint(R_n_m, p_n_m)`` maps a small displacement of a rigid body given at
  frame m to the same displacement given at frame n (``d_n = Ad @ d_m``); the
  same body's wrench maps the other way with the transpose
  (``F_m = Ad.T @ F_n``), so that ``F·d`` is frame-independent.
"""

from __future__ import annotations

import numpy as np


def skew(p):
    """Cross-product matrix of eq. (12): ``skew(p) @ q == np.cross(p, q)``.

    Parameters
    ----------
    p : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    p = np.asarray(p, dtype=float)
    out = np.zeros(p.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -p[..., 2], p[..., 1]
    out[..., 1, 0], out[..., 1, 2] = p[..., 2], -p[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -p[..., 1], p[..., 0]
    return out


def adjoint(R_n_m, p_n_m):
    """Displacement transform from frame m to frame n, eq. (11) with the mechanics made explicit.

    A rigid body's small displacement ``d_m = [v_m, θ_m]`` at the origin of
    frame m is, at the origin of frame n, ``v_n = R v_m + θ_n × (o_n − o_m)``,
    ``θ_n = R θ_m``, hence::

        Ad = [[R, skew(p) @ R],
              [0,          R]]      with p = o_m − o_n in frame n.

    The paper writes the upper-right block as ``−R·T`` with T the skew matrix of
    the offset; its sign depends on which way the offset points, so we state
    ours: ``p_n_m`` is the position of m's origin seen from n.

    Parameters
    ----------
    R_n_m : array_like, shape (..., 3, 3)
        Orientation of frame m in frame n.
    p_n_m : array_like, shape (..., 3)
        Position of m's origin relative to n's origin, in n's axes, mm.

    Returns
    -------
    ndarray, shape (..., 6, 6)
    """
    R = np.asarray(R_n_m, dtype=float)
    p = np.asarray(p_n_m, dtype=float)
    shape = np.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    Ad = np.zeros(shape + (6, 6))
    Ad[..., :3, :3] = R
    Ad[..., 3:, 3:] = R
    Ad[..., :3, 3:] = skew(p) @ R
    return Ad


def adjoint_inverse(Ad):
    """Inverse of :func:`adjoint` without a linear solve (maps n back to m).

    Parameters
    ----------
    Ad : ndarray, shape (..., 6, 6)

    Returns
    -------
    ndarray, shape (..., 6, 6)
    """
    R = Ad[..., :3, :3]
    Rt = np.swapaxes(R, -1, -2)
    out = np.zeros_like(Ad)
    out[..., :3, :3] = Rt
    out[..., 3:, 3:] = Rt
    out[..., :3, 3:] = -Rt @ Ad[..., :3, 3:] @ Rt
    return out


def rotation_matrix(rotations_deg):
    """``R = Rz @ Ry @ Rx`` from fixed-axis angles (rx, ry, rz) in degrees.

    Parameters
    ----------
    rotations_deg : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    a = np.asarray(rotations_deg, dtype=float)
    flat = a.reshape(-1, 3)
    from scipy.spatial.transform import Rotation  # here, not at the top: scipy.spatial is ~0.4 s of import

    # scipy's lower-case "xyz" is extrinsic: x first, then y, then z about fixed axes.
    R = Rotation.from_euler("xyz", flat, degrees=True).as_matrix()
    return R.reshape(a.shape[:-1] + (3, 3))


def rotation_angles(R):
    """Inverse of :func:`rotation_matrix`: fixed-axis (rx, ry, rz) in degrees.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)

    Returns
    -------
    ndarray, shape (..., 3)
    """
    R = np.asarray(R, dtype=float)
    flat = R.reshape(-1, 3, 3)
    from scipy.spatial.transform import Rotation

    a = Rotation.from_matrix(flat).as_euler("xyz", degrees=True)
    return a.reshape(R.shape[:-2] + (3,))


def rotation_vector_between(reached_deg, commanded_deg):
    """Rotation vector ``w`` (rad) with ``R(reached) = exp([w]×) R(commanded)``, base frame.

    The two orientations are fixed-axis angles (rx, ry, rz) in degrees (:func:`rotation_matrix`).
    Computed with unit quaternions, ``q = q_z q_y q_x`` and ``q_w = q_reached q_commanded*``, so
    a miss of 1e-6 rad keeps ≈ 1e-16 rad of absolute round-off (no ``arccos`` of a trace near 1);
    NumPy only (scipy's ``Rotation`` costs ≈ 5 µs per row, a large sweep has 10⁶ rows).

    Parameters
    ----------
    reached_deg, commanded_deg : array_like, shape (..., 3)
        Broadcast against each other; NaN rows give NaN.

    Returns
    -------
    ndarray, shape (..., 3)
        ``angle · axis`` with the angle in [0, π].
    """
    q = _quaternion_multiply(_quaternion(reached_deg), _quaternion(commanded_deg) * [1.0, -1.0, -1.0, -1.0])
    q = np.where(q[..., :1] < 0.0, -q, q)  # the shorter of the two equivalent rotations
    v = q[..., 1:]
    sin_half = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(sin_half, q[..., :1])
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(sin_half > 1e-8, angle / sin_half, 2.0 / q[..., :1])  # angle/sin(angle/2) -> 2/cos
    return scale * v


def _quaternion(rotations_deg):
    """Unit quaternions (w, x, y, z) of fixed-axis angles (rx, ry, rz), degrees: ``q_z q_y q_x``."""
    half = np.radians(np.asarray(rotations_deg, dtype=float)) / 2.0
    c, s = np.cos(half), np.sin(half)
    cx, cy, cz = c[..., 0], c[..., 1], c[..., 2]
    sx, sy, sz = s[..., 0], s[..., 1], s[..., 2]
    return np.stack(
        [
            cz * cy * cx + sz * sy * sx,
            cz * cy * sx - sz * sy * cx,
            cz * sy * cx + sz * cy * sx,
            sz * cy * cx - cz * sy * sx,
        ],
        axis=-1,
    )


def _quaternion_multiply(a, b):
    """Hamilton product of quaternions (w, x, y, z), broadcast over leading axes."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def euler_rate_matrix(rotations_deg):
    """Map from fixed-axis angle rates to the angular velocity, base frame.

    For ``R = Rz(c) Ry(b) Rx(a)``: ``ω = E @ [ȧ, ḃ, ċ]`` with columns
    ``E = [Rz Ry x̂, Rz ŷ, ẑ]`` (rad/rad).

    Parameters
    ----------
    rotations_deg : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    a = np.radians(np.asarray(rotations_deg, dtype=float))
    b, c = a[..., 1], a[..., 2]
    E = np.zeros(a.shape[:-1] + (3, 3))
    E[..., 0, 0] = np.cos(c) * np.cos(b)
    E[..., 1, 0] = np.sin(c) * np.cos(b)
    E[..., 2, 0] = -np.sin(b)
    E[..., 0, 1] = -np.sin(c)
    E[..., 1, 1] = np.cos(c)
    E[..., 2, 2] = 1.0
    return E


def frame_along(axis):
    """A rotation whose z-axis is ``axis`` (unit), x-axis horizontal where possible.

    Used for the body frames of a leg: z along the leg from its bottom to its top.

    Parameters
    ----------
    axis : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
        Columns are the frame's x, y, z axes in base coordinates.
    """
    z = np.asarray(axis, dtype=float)
    z = z / np.linalg.norm(z, axis=-1, keepdims=True)
    helper = np.where(np.abs(z[..., 2:3]) < 0.9, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)
