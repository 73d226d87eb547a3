"""The geometrically nonlinear elastokinematic model: exact Kirchhoff rods, rigid platform.

Each chain (lower flexure, rod, upper flexure) is a geometrically exact, extensible
Euler–Bernoulli/Kirchhoff rod — axial stretch, bending and torsion, finite rotations, **no
shear** by default (as the OpenSees corotational ``elasticBeamColumn`` reference); with
``NonlinearModel(shear=True)`` a Simo–Reissner (Cosserat) rod with shear stiffness κGA (the
``shear`` variant of the kernel, compiled only when used; docs/nonlinear.md, "Shear").
Its lower end is clamped to the slider at ``B_i + s_i e_i`` with the section normal along the
home leg axis; its upper end is clamped to the rigid platform at the upper joint, with the
same clamp orientation carried by the platform rotation.  Kernel: :mod:`elastokin.models._rod`.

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

Modules
-------
* :mod:`.state` — kernel data layout: ``Geometry``, ``Workspace``, ``SolverState`` (named tuples);
* :mod:`.policy` — the kinds of Newton iteration, their order and thresholds;
* :mod:`.equilibrium` — clamp targets, the platform equilibrium, the per-chain elimination
  shared by inverse and forward kinematics, the 6×6 assembly;
* :mod:`.newton` — the Newton solvers at one point (platform, free sliders), called through their address;
* :mod:`.batch` — continuation, warm starts along a batch, the locality order, threads, the home Jacobian;
* :mod:`.prepare` — a first solve from an empty numba cache: its compiles on every core;
* :mod:`.chain` — the single-chain problem (``solve_chain``, ``centerlines``);
* :mod:`.model` — :class:`NonlinearModel` and :class:`Tracker`.

Status codes and singularity thresholds: :mod:`elastokin.models._status`.
"""

from .batch import CHUNK, locality_order, solve_batch
from .chain import ChainSolution
from .model import DEFAULT_STEPS, DEFAULT_TANGENT_STEPS, IK_MODES, NonlinearModel, Tracker

__all__ = [
    "NonlinearModel",
    "Tracker",
    "ChainSolution",
    "locality_order",
    "solve_batch",
    "CHUNK",
    "IK_MODES",
    "DEFAULT_STEPS",
    "DEFAULT_TANGENT_STEPS",
]

from .. import _cache, _rod  # noqa: E402
from . import newton as _newton  # noqa: E402

# numba's cache misses edits to called kernels in other modules: clear it when models/ changed
_cache.clear_stale([_rod.closure, _newton.newton_inverse])
