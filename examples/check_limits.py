"""Every limit at once: which poses of a z sweep the platform can do, and why not the others.

Run: ``python examples/check_limits.py``.
"""

import numpy as np

import elastokin as ek


def main():
    platform = ek.load_platform("hou-6pss")
    poses = np.zeros((5, 6))
    poses[:, 2] = [0.0, 2.0, 4.0, 6.0, 8.0]  # lift P by z, mm
    res = ek.check(platform, poses, model="nonlinear")
    print(res.summary())
    for v in res.violations[:5]:
        print(" ", v)
    return res


if __name__ == "__main__":
    main()
