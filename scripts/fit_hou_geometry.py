#!/usr/bin/env python3
"""Refit the joint layout of the built-in ``hou-6pss`` platform to the paper's Table II.

The paper prints Table I (lengths, diameters, materials) but not its joint coordinates.  Table II
(inverse kinematics of five poses, two columns) pins them down: with the mirror symmetry about the
xz-plane that Table II shows, each mirror pair of legs answers four independent numbers (two
translation ratios and two rotation responses — the (3, 3, 3) mm row is the half-sum of the
first three), enough to fix the pair's line in space.

Parametrisation (10 geometric numbers + c_s), physical by construction:

* home height ``z_h`` of P above the base plane;
* per mirror pair k = 1, 2, 3 (legs 1/6, 2/5, 3/4): the upper joint on the ray at the nominal
  angle (15°, 105°, 135°) at radius ``r_k`` and height ``h_k`` below P, and the azimuth ``φ_k``
  of the leg; the leg's inclination follows from its 100 mm length and the lower joint lying in
  the base plane z = 0;
* the slider compliance ``c_s`` (log-parametrised).

The fit starts from the nominal layout (:func:`initial_guess`), so it is deterministic.  The
optimum is not unique — P's height and the joints' depth below P trade off almost freely —
but every optimum found reproduces Table II to the same minimax level.

The objective is a joint, weighted minimax over both columns on the one geometry: the
elastokinematic column with ``LinearModel(c_s)`` and the FEA column with ``c_s = ∞``, weighted
by the test tolerances (0.2 µm and 0.1 µm): minimise ``t`` subject to
``|Δ_EK| ≤ 0.2 µm · t`` and ``|Δ_FEA| ≤ 0.1 µm · t`` (SLSQP on the epigraph form, started from
a least-squares fit).

Run:  python scripts/fit_hou_geometry.py [--write src/elastokin/platforms/hou-6pss.toml]
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
from scipy.optimize import least_squares, minimize

import elastokin as ek
from elastokin import paper

NOMINAL_ANGLES = np.radians([15.0, 105.0, 135.0])  # upper joints of legs 1, 2, 3
MIRROR = np.array([1.0, -1.0, 1.0])
TOL_EK, TOL_FEA = 0.2e-3, 0.1e-3  # mm, the Table II test tolerances


def geometry(x):
    """Base joints (6, 3), platform joints (6, 3) and home height for parameters x (10,)."""
    z_h = x[0]
    base, upper = [], []
    for k in range(3):
        r, h, phi = x[1 + 3 * k : 4 + 3 * k]
        p = np.array([r * np.cos(NOMINAL_ANGLES[k]), r * np.sin(NOMINAL_ANGLES[k]), h])
        nz = (z_h + h) / 100.0
        n = np.array([math.sqrt(1.0 - nz**2) * np.cos(phi), math.sqrt(1.0 - nz**2) * np.sin(phi), nz])
        base.append(p + [0.0, 0.0, z_h] - 100.0 * n)
        upper.append(p)
    base = np.array(base + [base[2] * MIRROR, base[1] * MIRROR, base[0] * MIRROR])
    upper = np.array(upper + [upper[2] * MIRROR, upper[1] * MIRROR, upper[0] * MIRROR])
    return base, upper, z_h


def platform_for(template: ek.Platform, x) -> ek.Platform:
    base, upper, z_h = geometry(x)
    legs = tuple(
        ek.Leg(**{**leg.__dict__, "base_joint": tuple(b), "platform_joint": tuple(p)})
        for leg, b, p in zip(template.legs, base, upper)
    )
    return template.replace(legs=legs, home=(0.0, 0.0, z_h))


def residuals(z, template):
    """Table II deviations (mm): 30 elastokinematic, then 30 FEA."""
    p = platform_for(template, z[:-1])
    ek_col = ek.LinearModel(p, actuator_compliance=math.exp(z[-1])).inverse(paper.TABLE2_POSES, check_limits=False)
    fea_col = ek.LinearModel(p, actuator_compliance=math.inf).inverse(paper.TABLE2_POSES, check_limits=False)
    return np.r_[(ek_col - paper.TABLE2_ELASTOKINEMATIC).ravel(), (fea_col - paper.TABLE2_FEA).ravel()]


def initial_guess():
    """The nominal layout of the issue: upper joints at r = 25 mm, 8.554 mm below P; lower joints
    on a 90.75 mm radius at 30° + k·60°; P at 82.8653 mm; c_s = 100 mm/N."""
    z_h, r_up, h, r_base = 82.8653, 25.0, -8.554, 90.75
    x = [z_h]
    for k, base_angle in enumerate(np.radians([30.0, 90.0, 150.0])):
        upper = np.array([r_up * np.cos(NOMINAL_ANGLES[k]), r_up * np.sin(NOMINAL_ANGLES[k]), h + z_h])
        axis = upper - [r_base * np.cos(base_angle), r_base * np.sin(base_angle), 0.0]
        x += [r_up, h, float(np.arctan2(axis[1], axis[0]))]
    return np.array(x + [math.log(100.0)])


def fit(template: ek.Platform):
    z0 = initial_guess()
    lsq = least_squares(
        residuals, z0, args=(template,), x_scale=np.r_[1.0, [1.0, 1.0, 0.01] * 3, 1.0], xtol=1e-15, ftol=1e-15
    )
    weight = np.r_[np.full(30, 1.0 / TOL_EK), np.full(30, 1.0 / TOL_FEA)]

    def bounds(y):
        r = weight * residuals(y[:-1], template)
        return np.r_[y[-1] - r, y[-1] + r]

    y0 = np.r_[lsq.x, np.abs(weight * lsq.fun).max()]
    mm = minimize(
        lambda y: y[-1],
        y0,
        constraints=[{"type": "ineq", "fun": bounds}],
        method="SLSQP",
        options={"maxiter": 1000, "ftol": 1e-15},
    )
    return mm.x[:-1]


def update_toml(path, fitted: ek.Platform) -> None:
    """Rewrite the ``position``, ``base_joint`` and ``platform_joint`` lines of a platform file."""
    fmt = lambda v: "[" + ", ".join(f"{c:.7f}" for c in v) + "]"
    queues = {
        "position": [fitted.home],
        "base_joint": [leg.base_joint for leg in fitted.legs],
        "platform_joint": [leg.platform_joint for leg in fitted.legs],
    }
    out = []
    for line in open(path).read().splitlines():
        key = line.split("=")[0].strip()
        if key in queues and queues[key]:
            comment = line[line.index("#") :] if "#" in line else ""
            line = f"{line.split('=')[0]}= {fmt(queues[key].pop(0))}" + (f"        {comment}" if comment else "")
        out.append(line)
    open(path, "w").write("\n".join(out) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--write",
        metavar="FILE.toml",
        help="update the joint and home coordinates in this platform file in place (comments kept; 7 decimals, 0.1 nm)",
    )
    args = ap.parse_args(argv)
    template = ek.load_platform("hou-6pss")
    z = fit(template)
    fitted = platform_for(template, z[:-1])
    r = residuals(z, template)
    print(f"c_s = {math.exp(z[-1]):.2f} mm/N")
    print(f"max |Δ| elastokinematic column = {1e3 * np.abs(r[:30]).max():.4f} µm")
    print(f"max |Δ| FEA column (c_s = inf)  = {1e3 * np.abs(r[30:]).max():.4f} µm")
    print(f"home z = {fitted.home[2]:.7f} mm")
    for i, leg in enumerate(fitted.legs, start=1):
        b, p = np.array(leg.base_joint), np.array(leg.platform_joint)
        print(
            f"leg {i}: base_joint = [{b[0]:.7f}, {b[1]:.7f}, {b[2]:.7f}]  "
            f"platform_joint = [{p[0]:.7f}, {p[1]:.7f}, {p[2]:.7f}]  "
            f"(r_up = {np.hypot(*p[:2]):.5f}, r_base = {np.hypot(*b[:2]):.5f} mm)"
        )
    if args.write:
        update_toml(args.write, fitted)
        print(f"updated {args.write}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
