"""Rigid transforms and the command frames of a move: work frame, tool frame, pivot point.

Frames named here (all right-handed, mm):

* ``H`` — the *home* frame: origin at the platform point P at home, axes parallel to
  the base's.  The platform pose convention is the pose of ``P`` in ``H``: ``q = (x, y,
  z, rx, ry, rz)`` with ``T_H_P = [R(rx, ry, rz), (x, y, z)]`` and ``R = Rz·Ry·Rx``
  (fixed axes, x then y then z).
* ``P`` — the platform frame, fixed on the moving platform (origin P).
* ``W`` — the *work* (user) frame, fixed to the base: ``T_H_W`` (PI's KSW).
* ``T`` — the *tool* frame, fixed on the platform: ``T_P_T`` (PI's KST).
* ``C`` — the *command* frame: the tool's axes with its origin moved to the pivot point
  ``c`` (given in T): ``T_P_C = T_P_T · [I, c]``.

A *user pose* ``u`` is the pose of C in W, ``T_W_C(u) = [R(u_rot), u_xyz]``, in the same
units and rotation convention as a platform pose.  One formula links the two::

    T_H_P(q) = T_H_W · T_W_C(u) · T_P_C⁻¹

With the defaults (W = H, T = P, c = 0) a user pose *is* a platform pose.  Holding
``u_xyz`` and changing ``u_rot`` turns the platform about the pivot (the origin of C),
about the work frame's axes.  The pivot is part of how a pose is *written*, never part of
the platform's state: the same physical pose ``q`` reads as different ``u`` under
different pivots (see :meth:`Frames.from_platform`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..transforms import rotation_angles, rotation_matrix

__all__ = ["Transform", "Frames"]


def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


#: Largest offset (mm) of a work or tool frame or of the pivot: beyond it the products of the
#: frame conversions overflow, and no fixture is a kilometre from its platform.
MAX_FRAME_OFFSET = 1e6


@dataclass(frozen=True, eq=False)
class Transform:
    """A rigid transform, or a stack of them: ``x_A = R @ x_B + t`` for ``T_A_B``.

    Parameters
    ----------
    rotation : array_like, shape (..., 3, 3)
        Orientation of frame B in frame A (columns: B's axes in A's coordinates).
    translation : array_like, shape (..., 3)
        Position of B's origin in A, mm.

    Notes
    -----
    Build with :meth:`identity`, :meth:`from_pose` or :meth:`from_translation`; read with
    :meth:`as_pose`.  ``T_A_B @ T_B_C`` is ``T_A_C``.  Objects are immutable; every method
    returns a new one.
    """

    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        R = _readonly(self.rotation)
        t = _readonly(self.translation)
        if R.shape[-2:] != (3, 3):
            raise ConfigError(f"Transform rotation must have shape (..., 3, 3), got {R.shape}")
        if t.shape[-1:] != (3,):
            raise ConfigError(f"Transform translation must have shape (..., 3), got {t.shape}")
        if not (np.all(np.isfinite(R)) and np.all(np.isfinite(t))):
            raise ConfigError("Transform contains NaN or infinite values")
        err = np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max() if R.size else 0.0
        if err > 1e-9 or np.any(np.linalg.det(R) < 0):
            raise ConfigError(
                f"Transform rotation must be a proper rotation matrix (RᵀR = I, det R = +1); |RᵀR − I| = {err:.3g}"
            )
        object.__setattr__(self, "rotation", R)
        object.__setattr__(self, "translation", t)

    # -- constructors --------------------------------------------------------------------
    @classmethod
    def identity(cls) -> "Transform":
        return cls()

    @classmethod
    def from_pose(cls, pose) -> "Transform":
        """From ``(x, y, z, rx, ry, rz)``: mm and fixed-axis degrees, ``R = Rz·Ry·Rx``.

        Parameters
        ----------
        pose : array_like, shape (..., 6)
        """
        q = _as_poses(pose, "pose")
        return cls(rotation_matrix(q[..., 3:]), q[..., :3])

    @classmethod
    def from_translation(cls, translation) -> "Transform":
        """A pure translation, mm, shape (..., 3)."""
        t = np.asarray(translation, dtype=float)
        return cls(np.broadcast_to(np.eye(3), t.shape[:-1] + (3, 3)), t)

    # -- views and algebra -----------------------------------------------------------------
    def as_pose(self) -> np.ndarray:
        """``(x, y, z, rx, ry, rz)``, mm and degrees, shape (..., 6)."""
        return np.concatenate([self.translation, rotation_angles(self.rotation)], axis=-1)

    def inv(self) -> "Transform":
        """``T_B_A`` from ``T_A_B``."""
        Rt = np.swapaxes(self.rotation, -1, -2)
        return Transform(Rt, -np.einsum("...ab,...b->...a", Rt, self.translation))

    def __matmul__(self, other: "Transform") -> "Transform":
        if not isinstance(other, Transform):
            return NotImplemented
        R = self.rotation @ other.rotation
        t = np.einsum("...ab,...b->...a", self.rotation, other.translation) + self.translation
        return Transform(R, t)

    def apply(self, points) -> np.ndarray:
        """Points given in B, expressed in A: ``R p + t``, shape (..., 3), mm."""
        p = np.asarray(points, dtype=float)
        return np.einsum("...ab,...b->...a", self.rotation, p) + self.translation

    @property
    def is_identity(self) -> bool:
        return bool(np.array_equal(self.rotation, np.eye(3)) and not np.any(self.translation))

    def __eq__(self, other):
        if not isinstance(other, Transform):
            return NotImplemented
        return bool(
            self.rotation.shape == other.rotation.shape
            and np.array_equal(self.rotation, other.rotation)
            and np.array_equal(self.translation, other.translation)
        )

    __hash__ = None

    def __repr__(self) -> str:
        if self.rotation.ndim == 2:
            return f"Transform.from_pose({np.round(self.as_pose(), 9).tolist()})"
        return f"Transform(<stack of {self.rotation.shape[:-2]}>)"


@dataclass(frozen=True)
class Frames:
    """Where commanded poses are written: work frame, tool frame and pivot point.

    Parameters
    ----------
    work : Transform
        ``T_H_W``: the work frame W in the home frame H (origin at P at home, base
        axes).  Default: W = H.
    tool : Transform
        ``T_P_T``: the tool frame T on the platform, in the platform frame P.
        Default: T = P.
    pivot : array_like, shape (3,)
        The point rotations act about, in the tool frame, mm.  Default ``(0, 0, 0)``:
        the tool origin, which by default is P.

    Notes
    -----
    A user pose ``u`` is the pose of the command frame C (tool axes, origin at the pivot)
    in W, and ``T_H_P(q) = T_H_W · T_W_C(u) · T_P_C⁻¹`` with ``T_P_C = T_P_T · [I, pivot]``.
    Use :meth:`zeroed` for PI's convention that home reads zero whatever the pivot.
    """

    work: Transform = field(default_factory=Transform)
    tool: Transform = field(default_factory=Transform)
    pivot: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        for name in ("work", "tool"):
            value = getattr(self, name)
            if not isinstance(value, Transform) or value.rotation.ndim != 2:
                raise ConfigError(
                    f"Frames.{name} must be a single Transform (e.g. Transform.from_pose([...])), got {value!r}"
                )
            if not np.abs(value.translation).max() <= MAX_FRAME_OFFSET:
                raise ConfigError(
                    f"Frames.{name} is {np.abs(value.translation).max():.3g} mm from its reference; offsets of a frame "
                    f"are at most {MAX_FRAME_OFFSET:g} mm (1 km)"
                )
        c = np.asarray(self.pivot, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ConfigError(f"Frames.pivot must be 3 finite numbers (mm, tool frame), got {self.pivot!r}")
        if not np.abs(c).max() <= MAX_FRAME_OFFSET:
            raise ConfigError(f"Frames.pivot must be within {MAX_FRAME_OFFSET:g} mm (1 km) of P, got {self.pivot!r}")
        object.__setattr__(self, "pivot", tuple(float(v) for v in c))

    # -- derived frames --------------------------------------------------------------------
    @property
    def T_P_C(self) -> Transform:
        """The command frame C in the platform frame P: tool axes, origin at the pivot."""
        return self.tool @ Transform.from_translation(self.pivot)

    @property
    def is_default(self) -> bool:
        """True when user poses are platform poses (W = H, T = P, pivot at P)."""
        return self.work.is_identity and self.T_P_C.is_identity

    # -- conversions -------------------------------------------------------------------------
    def to_platform(self, poses) -> np.ndarray:
        """Platform poses (P in H) for user poses (C in W).

        Parameters
        ----------
        poses : array_like, shape (..., 6)
            User poses: mm in W's axes and fixed-axis degrees.

        Returns
        -------
        ndarray, shape (..., 6)
            Platform poses: P's displacement from home (mm) and rotation about P (degrees).
        """
        u = _as_poses(poses, "user poses")
        if self.is_default:
            return u.copy()
        T_H_P = self.work @ Transform.from_pose(u) @ self.T_P_C.inv()
        return T_H_P.as_pose()

    def from_platform(self, poses) -> np.ndarray:
        """User poses (C in W) for platform poses (P in H); inverse of :meth:`to_platform`.

        Parameters
        ----------
        poses : array_like, shape (..., 6)
            Platform poses, mm and degrees.

        Returns
        -------
        ndarray, shape (..., 6)
        """
        q = _as_poses(poses, "platform poses")
        if self.is_default:
            return q.copy()
        T_W_C = self.work.inv() @ Transform.from_pose(q) @ self.T_P_C
        return T_W_C.as_pose()

    def reference(self) -> np.ndarray:
        """The user pose of the platform at home, shape (6,)."""
        return self.from_platform(np.zeros(6))

    # -- new frames ----------------------------------------------------------------------------
    def with_pivot(self, pivot) -> "Frames":
        """The same frames with another pivot (tool frame, mm); the platform does not move."""
        return dataclasses.replace(self, pivot=tuple(np.asarray(pivot, dtype=float)))

    def with_tool(self, tool: Transform) -> "Frames":
        return dataclasses.replace(self, tool=tool)

    def with_work(self, work: Transform) -> "Frames":
        return dataclasses.replace(self, work=work)

    def zeroed(self) -> "Frames":
        """Frames whose work frame is the command frame at home, so home reads ``u = 0``.

        Then ``u_xyz`` is the pivot's displacement from its home position and ``u_rot`` a
        rotation about the pivot, both in the tool's home axes — the convention of PI's
        pivot point (SPI) and SmarPod's pivot with the default coordinate systems.
        """
        return dataclasses.replace(self, work=self.T_P_C)


def _as_poses(x, name) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0 or a.shape[-1] != 6:
        raise ConfigError(
            f"{name} must have shape (..., 6) (x, y, z in mm, rx, ry, rz in degrees), got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} contain NaN or infinite values")
    return a
