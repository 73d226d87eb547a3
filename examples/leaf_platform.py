"""The leaf-spring platform against the paper's: inverse and forward kinematics and stresses at x = 6 mm.

Run: ``python examples/leaf_platform.py``.  ``hou-6pss-leaf`` (docs/leaf-platform.md) replaces each
⌀1 mm wire flexure of ``hou-6pss`` by two crossed 2.0 × 0.53 mm leaves of the same bending
compliance: the slider inputs for a pose barely change, the stresses do.
"""

import numpy as np

import elastokin as ek


def main():
    pose = np.array([6.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # x = 6 mm
    out = {}
    for name in ("hou-6pss", "hou-6pss-leaf"):
        model = ek.NonlinearModel(ek.load_platform(name))
        res = model.solve_inverse(pose[None])  # equilibrium IK, with the stresses
        s = res.actuators[0]  # slider inputs s1..s6, mm
        back = model.forward(s)  # the pose they produce, mm and degrees
        seg = res.extras["segment_stress"][0]  # (6 legs, segments), MPa; NaN beyond a chain's end
        out[name] = {"actuators": s, "forward": back, "segment_stress": seg}
        print(
            f"{name:>14}: s = {np.array2string(s, precision=4)} mm, forward error "
            f"{np.abs(back - pose).max():.1e} mm/deg, peak stress {np.nanmax(seg):.0f} MPa "
            f"(leg {np.nanargmax(np.nanmax(seg, axis=1)) + 1})"
        )
    diff = np.abs(out["hou-6pss-leaf"]["actuators"] - out["hou-6pss"]["actuators"])
    print(f"inputs differ by at most {diff.max():.4f} mm (slider {diff.argmax() + 1})")
    print("leaf stresses of leg 2, base upwards [MPa]:", np.round(out["hou-6pss-leaf"]["segment_stress"][1], 1))
    out["difference"] = diff
    return out


if __name__ == "__main__":
    main()
