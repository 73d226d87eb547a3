"""Inverse and forward kinematics of the built-in platform with the three models.

Run: ``python examples/ik_fk.py``.  A pose (mm, degrees) → slider inputs (mm) → back.
"""

import numpy as np

import elastokin as ek


def main():
    platform = ek.load_platform("hou-6pss")
    pose = np.array([6.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # x = 6 mm
    out = {}
    for name in ("rigid", "linear", "nonlinear"):
        model = ek.MODELS[name](platform)
        s = model.inverse(pose)  # slider inputs s1..s6, mm
        back = model.forward(s)  # the pose they produce, mm and degrees
        print(
            f"{name:>9}: s = {np.array2string(s, precision=4)} mm, forward error {np.abs(back - pose).max():.1e} mm/deg"
        )
        out[name] = s, back
    # a batch with per-pose status and the flexure stresses
    res = ek.NonlinearModel(platform).solve_inverse([[6, 0, 0, 0, 0, 0], [0, 0, 0, 3, 3, 3]])
    print(
        "status:",
        [str(v) for v in res.status],
        "· peak flexure stress [MPa]:",
        np.round(res.extras["flexure_stress"].max(axis=(1, 2)), 1),
    )
    out["batch"] = res
    return out


if __name__ == "__main__":
    main()
