"""A circle of radius 6 mm in the xy plane, timed at 1 kHz, checked, written as setpoints.

Run: ``python examples/trajectory.py [OUT.csv]`` (default ``circle.csv``).
"""

import sys

import elastokin as ek


def main(out="circle.csv"):
    platform = ek.load_platform("hou-6pss")
    path = ek.circle(6.0, plane="xy", center=[0, 0, 0, 0, 0, 0], start_angle=0.0)
    limits = ek.MotionLimits(velocity=20.0, acceleration=200.0)  # mm/s (deg/s), mm/s² (deg/s²)
    traj = ek.plan(path, platform, model="nonlinear", limits=limits, rate=1000.0)
    traj.to_csv(out)  # t,x,y,z,rx,ry,rz,s1..s6 (s, mm, deg, mm)
    print(
        f"{len(traj.times)} samples over {traj.duration:.3f} s; stroke margin "
        f"{traj.check.margins['stroke'].min():.3f} mm; wrote {out}"
    )
    return traj


if __name__ == "__main__":
    main(*sys.argv[1:])
