"""``make setup``'s kernel warm-up: compile (or load from the cache) every model kernel once.

Apart from :mod:`._cache` (which the nonlinear package imports on load) so that the two do not
import each other.
"""

from __future__ import annotations


def warm(shear: bool = False, platform=None) -> None:
    """Compile (or load) every model kernel: the three nonlinear solves, with and without
    diagnostics, a Tracker, the single-chain solve, and the rigid model.  ``shear=True``: those
    of ``NonlinearModel(shear=True)`` (a compile of their own).  ``platform`` (default the
    built-in hou-6pss, round sections): a platform whose kernel variant to compile — one with a
    rectangular section has kernels of its own (two bending stiffnesses)."""
    import numpy as np

    from ..platform import load_platform
    from .nonlinear import NonlinearModel
    from .rigid import RigidModel

    platform = load_platform() if platform is None else platform
    pose = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    for ik_mode in ("equilibrium", "free-sliders"):
        model = NonlinearModel(platform, ik_mode=ik_mode, shear=shear)
        s = model.inverse(pose)
        model.solve_inverse(pose)
        model.tracker().inverse(pose)
    model.forward(s)
    model.solve_forward(s)
    model.tracker().forward(s)
    model.solve_chain(0, 0.0, platform.upper_joints_home[0], np.eye(3))
    rigid = RigidModel(platform)
    rigid.forward(rigid.inverse(pose))
