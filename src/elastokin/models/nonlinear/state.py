"""Kernel data layout: the geometry, the workspace and the solver state, as named tuples.

numba compiles a :func:`collections.namedtuple` into a struct with static field access, so the
kernels read ``geo.rails`` or ``ws.JLU`` at no cost over a positional tuple.  Three records:

* :class:`Geometry` — the constant arrays of a model (built once, :func:`geometry`);
* :class:`Workspace` — every buffer a solve writes (:func:`make_workspace`), including the
  factorised chain blocks and the *tips* the predictor starts from;
* :class:`SolverState` — what a batch (or a :class:`~elastokin.models.nonlinear.Tracker`)
  carries from one pose to the next (:func:`make_state`).

The load is a (3, 6) array (:data:`LOAD_WRENCH`, :data:`LOAD_WEIGHT`, :data:`LOAD_COM` rows).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from ...platform import Platform
from ...sections import shear_coefficient
from ...transforms import frame_along
from .. import _rod
from .._entry import integrator_address
from .._rod import N_CHAINS, N_SEG_PROPS, N_STATE

#: The constant arrays the kernels read (one argument).
Geometry = namedtuple(
    "Geometry",
    [
        "base",  # (6, 3) lower joints at s = 0, base frame, mm
        "rails",  # (6, 3) unit rail directions e_i
        "joints",  # (6, 3) upper joints p_i, platform frame, mm from P
        "home",  # (3,) P at home, base frame, mm
        "clamp_frames",  # (6, 3, 3) lower clamp section frames R0_i (d3 along the home leg axis)
        "segments",  # (6, 3, N_SEG_PROPS) per leg and segment: length, EA, EI, GJ, radius, κGA
        "steps",  # (3,) int: Runge–Kutta steps of the state, per segment
        "joint_radius",  # max |p_i|, mm: a rotation correction δφ (rad) counts as δφ · this (mm)
        "tangent_steps",  # (3,) int: steps of the tangent (Newton Jacobian) integration
        "rk_weights",  # Butcher weights b of the integrator, a tuple: its length (a compile-time
        # constant) selects the method, so only the one in use is compiled
        "shear",  # () no shear (Kirchhoff rods), (True,) Simo–Reissner rods: selects the kernel
        # variant at compile time in the same way
        "integrator",  # address of the chain integrator of this method and rod theory
        # (_rod.integrator_address; the kernels call it through _rod.integrate_chains)
    ],
)

#: Every buffer of one solve.  Lanes (the last axis of Y, Yt, tips) are the chains.
Workspace = namedtuple(
    "Workspace",
    [
        "Y",  # (N_STATE, 6) chain states at the upper ends, fine grid
        "Yt",  # (N_STATE, 6) the same from the tangent integration (its own grid)
        "rk",  # integrator scratch (_rod.make_work)
        "stress",  # (6, 2) flexure stresses of the last integration with stresses, MPa
        "g",  # (6,) closure residual of one chain
        "J",  # (6, 6) scratch Jacobian of one chain
        "MAt",  # (3, 3) ∂g_rot/∂φ of one chain (−MAt)
        "A",  # (3, 3) scratch of closure
        "U",  # (6, 6) per chain J⁻¹ g
        "V",  # (6, 6, 6) per chain J⁻¹ ∂g/∂x_b for the primary unknowns x (column b)
        "G",  # (6, 6) ∂g_i/∂x of one chain (forward: ∂g/∂q)
        "H",  # (7, 7) the platform system (6×6 used)
        "H_piv",  # (7,) its pivots
        "rhs",  # (7,) its right-hand side
        "JLU",  # (6, 6, 6) per-chain LU factors of ∂g_i/∂λ_i (kept for chord steps)
        "JPIV",  # (6, 6) their pivots
        "F7",  # (6, 7, 7) per-chain 7×7 LU factors (free sliders)
        "F7PIV",  # (6, 7) their pivots
        "P",  # (6, 3) upper clamp positions
        "Rt",  # (6, 3, 3) upper clamp frames
        "r0",  # (6, 3) lower clamp positions
        "arm",  # (6, 3) R_platform p_i
        "wrench",  # (6,) net platform wrench (equilibrium residual), N, N·mm
        "R_tmp",  # (3, 3) scratch rotation
        "vecs",  # (4, 3) scratch vectors
        "tips",  # (12, 6) (r, R) of the upper ends of the last converged state
        "tip_r0",  # (6, 3) the lower clamps those tips were integrated from
        "flags",  # (2,) int: [FACTORISED], [TIPS_VALID]
    ],
)
#: ``flags`` slots: the factorised blocks (JLU, V, H or F7) belong to the current state; the
#: tips are those of the current state (the predictor may start from them).
FACTORISED, TIPS_VALID = 0, 1

#: What a batch carries from pose to pose: the workspace, the state (s, t, Rp, λ), the
#: target it solves and ``have[0] = 1`` when it is the converged solution there.
SolverState = namedtuple("SolverState", ["ws", "s", "t", "Rp", "lam", "target", "have"])

#: The factorised Newton Jacobian at home, per mode (copied into a workspace by a cold start).
HomeJacobian = namedtuple("HomeJacobian", ["JLU", "JPIV", "V", "H", "H_piv", "F7", "F7PIV"])

#: Rows of the load table (3, 6): the constant wrench at P (external + payload weight, N, N·mm),
#: the payload weight (first 3, N) and the payload centre of mass (first 3, platform frame, mm).
LOAD_WRENCH, LOAD_WEIGHT, LOAD_COM = 0, 1, 2


def make_workspace():
    """A zeroed :class:`Workspace` (built in Python: a kernel allocating it cost a compile of
    its own, and returning it to Python boxes the same arrays that NumPy allocates here)."""
    return Workspace(
        np.zeros((N_STATE, N_CHAINS)),
        np.zeros((N_STATE, N_CHAINS)),
        _rod.make_work(),
        np.zeros((N_CHAINS, 2)),
        np.zeros(6),
        np.zeros((6, 6)),
        np.zeros((3, 3)),
        np.zeros((3, 3)),
        np.zeros((6, 6)),
        np.zeros((6, 6, 6)),
        np.zeros((6, 6)),
        np.zeros((7, 7)),
        np.zeros(7, dtype=np.int64),
        np.zeros(7),
        np.zeros((6, 6, 6)),
        np.zeros((6, 6), dtype=np.int64),
        np.zeros((6, 7, 7)),
        np.zeros((6, 7), dtype=np.int64),
        np.zeros((6, 3)),
        np.zeros((6, 3, 3)),
        np.zeros((6, 3)),
        np.zeros((6, 3)),
        np.zeros(6),
        np.zeros((3, 3)),
        np.zeros((4, 3)),
        np.zeros((12, N_CHAINS)),
        np.zeros((6, 3)),
        np.zeros(2, dtype=np.int64),
    )


def make_state():
    """A :class:`SolverState` at home with no solution yet (``have[0] = 0``)."""
    return SolverState(
        make_workspace(),
        np.zeros(6),
        np.zeros(3),
        np.eye(3),
        np.zeros((6, 6)),
        np.zeros(6),
        np.zeros(1, dtype=np.int64),
    )


def geometry(platform: Platform, steps, tangent_steps, integrator, shear: bool = False) -> Geometry:
    """The :class:`Geometry` of a platform for the given discretisation (and rod theory: ``shear``)."""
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
            # κGA, N: κ of a solid circle, Cowper (1966) (sections.shear_coefficient)
            seg[i, j, _rod.SEG_GA] = shear_coefficient(mat.poisson_ratio) * mat.shear_modulus * sec.area
    # copies, writeable: a platform's read-only arrays would give the kernels another argument
    # type (a compile of their own, and not the type of geometry_type, which prepare compiles for)
    joints = np.array(platform.platform_joints, dtype=float, order="C")
    return Geometry(
        base=np.array(platform.base_joints, dtype=float, order="C"),
        rails=np.array(platform.directions, dtype=float, order="C"),
        joints=joints,
        home=np.array(platform.home_position, dtype=float, order="C"),
        clamp_frames=np.ascontiguousarray(frame_along(platform.leg_axes)),
        segments=seg,
        steps=np.asarray(steps, dtype=np.int64),
        joint_radius=float(np.linalg.norm(joints, axis=1).max()),
        tangent_steps=np.asarray(tangent_steps, dtype=np.int64),
        rk_weights=tuple(float(b) for b in _rod.TABLEAUX[integrator][1]),
        shear=(True,) if shear else (),
        integrator=integrator_address(integrator, shear),
    )


def geometry_type(integrator: str, shear: bool = False):
    """numba's type of the :class:`Geometry` of any platform for ``integrator`` and ``shear``
    (the arrays' shapes are those of every 6-PSS platform; the method and rod theory are the
    tuple lengths), from placeholder values: no integrator is compiled or loaded."""
    from numba import typeof

    z = np.zeros
    placeholder = Geometry(
        base=z((6, 3)),
        rails=z((6, 3)),
        joints=z((6, 3)),
        home=z(3),
        clamp_frames=z((6, 3, 3)),
        segments=z((6, 3, N_SEG_PROPS)),
        steps=z(3, dtype=np.int64),
        joint_radius=0.0,
        tangent_steps=z(3, dtype=np.int64),
        rk_weights=tuple(float(b) for b in _rod.TABLEAUX[integrator][1]),
        shear=(True,) if shear else (),
        integrator=0,
    )
    return typeof(placeholder)


def load_table(payload_mass, payload_com, gravity, wrench) -> np.ndarray:
    """The (3, 6) load table (rows :data:`LOAD_WRENCH`, :data:`LOAD_WEIGHT`, :data:`LOAD_COM`).

    ``payload_mass`` kg, ``payload_com`` mm (platform frame), ``gravity`` m/s², ``wrench`` N, N·mm.
    """
    weight = payload_mass * np.asarray(gravity, dtype=float)  # kg · m/s² = N
    table = np.zeros((3, 6))
    table[LOAD_WRENCH] = wrench
    table[LOAD_WRENCH, :3] += weight
    table[LOAD_WEIGHT, :3] = weight
    table[LOAD_COM, :3] = payload_com
    return table
