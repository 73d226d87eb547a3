"""The nonlinear rod model against a geometrically nonlinear FEA of the whole platform.

Run: ``python examples/fea_comparison.py [calculix|opensees]`` (default opensees, ≈ 1 s per pose;
calculix ≈ 2 s).  Both are asked the paper's FEA question: P held at the pose, sliders free.
"""

import sys

import numpy as np

import elastokin as ek


def main(solver="opensees"):
    platform = ek.load_platform("hou-6pss")
    poses = np.array([[6.0, 0, 0, 0, 0, 0], [0, 0, 0, 3.0, 3.0, 3.0]])
    rods = ek.NonlinearModel(platform, ik_mode="free-sliders").solve_inverse(poses)
    fea = ek.fea.FEAModel(platform, solver=solver).solve_inverse(poses)
    diff_um = np.abs(rods.actuators - fea.actuators).max(axis=1) * 1e3
    for pose, d, a, b in zip(poses, diff_um, rods.extras["flexure_stress"], fea.extras["flexure_stress"]):
        print(f"pose {pose}: max |Δs| = {d:.3f} µm; peak stress {a.max():.1f} (rods) vs {b.max():.1f} MPa ({solver})")
    return rods, fea


if __name__ == "__main__":
    main(*sys.argv[1:])
