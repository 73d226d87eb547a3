"""``elastokin table2``: the paper's Table II next to our models."""

from __future__ import annotations

import math

import numpy as np

from .. import paper
from . import _common as c


def register(sub):
    p = sub.add_parser(
        "table2",
        help="reproduce the paper's Table II (inverse kinematics of five poses) with the models",
        description="Actuator inputs (mm) for the five poses of Table II: the paper's columns, "
        "our LinearModel (default c_s and c_s = inf) and RigidModel, and the deviations in µm.",
        formatter_class=c.formatter(),
    )
    c.add_platform_arg(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    p.set_defaults(handler=run)


def compute(platform) -> dict:
    """Every column of the comparison, each shape (5, 6), mm."""
    from ..models import LinearModel, RigidModel  # imported here: the CLI starts without numba

    poses = paper.TABLE2_POSES
    return {
        "paper_elastokinematic": np.array(paper.TABLE2_ELASTOKINEMATIC),
        "paper_fea": np.array(paper.TABLE2_FEA),
        "linear": LinearModel(platform).inverse(poses),
        "linear_free_sliders": LinearModel(platform, actuator_compliance=math.inf).inverse(poses),
        "rigid": RigidModel(platform).inverse(poses),
    }


def run(args) -> int:
    platform = c.load_platform_arg(args)
    cols = compute(platform)
    if args.json:
        c.print_json({"platform": platform.name, "poses": paper.TABLE2_POSES, **{k: v for k, v in cols.items()}})
        return 0
    print(f"Table II — inverse kinematics, actuator inputs s1..s6 [mm] · platform {platform.name}")
    heads = ["pose (x y z mm, rx ry rz deg)", "column"] + [f"s{i} [mm]" for i in range(1, 7)]
    rows = []
    for k, pose in enumerate(paper.TABLE2_POSES):
        label = " ".join(f"{v:g}" for v in pose)
        for name, values in cols.items():
            rows.append([label if name == "paper_elastokinematic" else "", name] + [f"{v:.5f}" for v in values[k]])
    print(c.table(rows, heads))
    ek_dev = 1e3 * np.abs(cols["linear"] - cols["paper_elastokinematic"]).max()
    fea_dev = 1e3 * np.abs(cols["linear_free_sliders"] - cols["paper_fea"]).max()
    rigid_dev = 1e3 * np.abs(cols["rigid"] - cols["paper_fea"]).max()
    print()
    print(f"max |linear - paper elastokinematic|        = {ek_dev:.3f} µm (c_s = 150.25 mm/N)")
    print(f"max |linear (c_s = inf) - paper FEA|        = {fea_dev:.3f} µm")
    print(f"max |rigid (nonlinear, no flexure) - paper FEA| = {rigid_dev:.1f} µm")
    return 0
