"""Rigid legs of constant length: the exact kinematics of a 6-PSS with ideal spherical joints.

Leg *i* keeps ``|P_i − B_i − s_i e_i| = L_i`` with ``P_i = h + t + R p_i`` the
upper joint (base frame), ``B_i`` the lower joint at ``s = 0``, ``e_i`` the rail
direction and ``L_i`` the leg length.  The inverse is a quadratic per leg; the
forward is Newton's method on the six closure equations with the analytic
Jacobian.
"""

from __future__ import annotations

import numpy as np

from ..platform import Platform
from ..transforms import euler_rate_matrix, rotation_matrix
from .base import KinematicModel, closed_form_result

#: The Jacobian is called singular above this condition number.
SINGULAR_CONDITION = 1e10


class RigidModel(KinematicModel):
    """Constant-length legs between ideal spherical joints (exact, nonlinear).

    Parameters
    ----------
    platform : Platform
    tolerance : float
        Forward solve: stop when every leg closes to this, mm.
    max_iterations : int
        Forward solve: Newton iterations before reporting ``"not-converged"``.
    """

    name = "rigid"

    def __init__(self, platform: Platform, tolerance: float = 1e-10, max_iterations: int = 50):
        super().__init__(platform)
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self._branch = np.sign(np.einsum("ij,ij->i", platform.leg_axes, platform.directions))
        #: Leg lengths, mm: the joint spans at home (equal to the flexure + rod lengths within
        #: the config's straightness tolerance), so that home is exactly s = 0.
        self.leg_lengths = np.linalg.norm(platform.upper_joints_home - platform.base_joints, axis=1)

    def upper_joints(self, poses) -> np.ndarray:
        """Upper joints in the base frame for poses (mm, deg), shape (n, 6, 3), mm."""
        poses = np.asarray(poses, dtype=float).reshape(-1, 6)
        R = rotation_matrix(poses[:, 3:])
        p = self.platform
        return p.home_position + poses[:, None, :3] + np.einsum("nab,ib->nia", R, p.platform_joints)

    def _solve_inverse(self, poses):
        p = self.platform
        w = self.upper_joints(poses) - p.base_joints  # (n, 6, 3)
        we = np.einsum("nia,ia->ni", w, p.directions)
        disc = we**2 - np.einsum("nia,nia->ni", w, w) + self.leg_lengths**2
        reachable = disc >= 0.0
        root = np.sqrt(np.where(reachable, disc, 0.0))
        # the root continuous with home (s = 0), written without cancellation
        denom = we + self._branch * root
        s = (np.einsum("nia,nia->ni", w, w) - self.leg_lengths**2) / np.where(denom == 0.0, np.inf, denom)
        s = np.where(reachable, s, np.nan)
        n = poses.shape[0]
        status = np.full(n, "ok", dtype=object)
        reason = np.full(n, "", dtype=object)
        for k in np.flatnonzero(~reachable.all(axis=1)):
            leg = int(np.flatnonzero(~reachable[k])[0])
            status[k] = "unreachable"
            reason[k] = (
                f"leg {leg + 1} is too short to reach its platform joint from its rail "
                f"(short by {np.sqrt(-disc[k, leg] + 0.0):.4g} mm in the rail's normal plane)"
            )
        return closed_form_result(poses, s, status, reason)

    def leg_closure(self, poses, actuators) -> np.ndarray:
        """``|P_i − B_i − s_i e_i| − L_i`` (mm), shape (n, 6)."""
        p = self.platform
        w = self.upper_joints(poses) - p.base_joints - actuators[:, :, None] * p.directions
        return np.linalg.norm(w, axis=2) - self.leg_lengths

    def closure_jacobian(self, poses, actuators) -> np.ndarray:
        """∂(leg closure)/∂(pose), shape (n, 6, 6): mm/mm and mm/rad (rotation columns per rad).

        Row i is ``[n̂_iᵀ, ((R p_i) × n̂_i)ᵀ E]`` with ``n̂_i`` the unit leg vector and
        E the fixed-axis angle-rate matrix.
        """
        p = self.platform
        poses = np.asarray(poses, dtype=float).reshape(-1, 6)
        R = rotation_matrix(poses[:, 3:])
        arm = np.einsum("nab,ib->nia", R, p.platform_joints)
        w = p.home_position + poses[:, None, :3] + arm - p.base_joints - actuators[:, :, None] * p.directions
        nhat = w / np.linalg.norm(w, axis=2, keepdims=True)
        E = euler_rate_matrix(poses[:, 3:])
        rot = np.einsum("nia,nab->nib", np.cross(arm, nhat), E)
        return np.concatenate([nhat, rot], axis=2)

    def _solve_forward(self, actuators):
        n = actuators.shape[0]
        deg = np.r_[np.ones(3), np.full(3, 180.0 / np.pi)]
        # cold start: the rigid linearisation at home
        J0 = self.closure_jacobian(np.zeros((1, 6)), np.zeros((1, 6)))[0]
        rail = np.einsum("ia,ia->i", self.platform.leg_axes, self.platform.directions)
        q = np.linalg.solve(J0, (actuators * rail).T).T * deg
        iterations = np.zeros(n, dtype=int)
        residual = np.full(n, np.inf)
        active = np.ones(n, dtype=bool)
        singular = np.zeros(n, dtype=bool)
        for it in range(self.max_iterations + 1):
            idx = np.flatnonzero(active)
            f = self.leg_closure(q[idx], actuators[idx])
            residual[idx] = np.abs(f).max(axis=1)
            done = residual[idx] <= self.tolerance
            active[idx[done]] = False
            idx, f = idx[~done], f[~done]
            if idx.size == 0 or it == self.max_iterations:
                break
            J = self.closure_jacobian(q[idx], actuators[idx])
            bad = ~(np.linalg.cond(J) < SINGULAR_CONDITION)
            singular[idx[bad]] = True
            active[idx[bad]] = False
            idx, f, J = idx[~bad], f[~bad], J[~bad]
            q[idx] += np.linalg.solve(J, -f[..., None])[..., 0] * deg
            iterations[idx] += 1
        converged = (residual <= self.tolerance) & ~singular
        status = np.where(converged, "ok", np.where(singular, "singular", "not-converged")).astype(object)
        reason = np.full(n, "", dtype=object)
        for k in np.flatnonzero(~converged):
            reason[k] = (
                "the leg-closure Jacobian is near-singular (condition number above "
                f"{SINGULAR_CONDITION:.0e}); the platform is at or near a singular configuration"
                if singular[k]
                else f"Newton did not close the legs to {self.tolerance:g} mm in {self.max_iterations} "
                f"iterations (residual {residual[k]:.3g} mm); the inputs may be outside the assembly range"
            )
        return dict(
            poses=q,
            actuators=actuators,
            status=status,
            reason=reason,
            converged=converged,
            iterations=iterations,
            residual=residual,
            extras={},
        )
