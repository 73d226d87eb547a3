"""``elastokin stiffness``: the 6×6 platform stiffness at home and each leg's stiffness."""

from __future__ import annotations


from ..conventions import POSE_AXES as LABELS
from . import _common as c


def register(sub):
    p = sub.add_parser(
        "stiffness",
        help="6x6 platform stiffness at P with the sliders locked, and per-leg stiffness",
        description="Platform stiffness at P at home, sliders locked (linear model, eqs. 19-21). "
        "Blocks: N/mm (force/translation), N/rad (force/rotation and moment/translation, N·mm/mm), "
        "N·mm/rad (moment/rotation).",
        formatter_class=c.formatter(),
    )
    c.add_platform_arg(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(handler=run)


def run(args) -> int:
    platform = c.load_platform_arg(args)
    from ..models import LinearModel  # imported here: the CLI starts without numba

    k = LinearModel(platform).stiffness()
    if args.json:
        c.print_json(
            {
                "platform": platform.name,
                "stiffness": k.platform,
                "units": "N/mm | N/rad ; N/rad | N*mm/rad  ([translation, rotation] order)",
                "leg_axial_N_per_mm": k.leg_axial,
                "leg_lateral_N_per_mm": k.leg_lateral,
            }
        )
        return 0
    print(f"platform stiffness at P, sliders locked · platform {platform.name}")
    print("rows/cols: x y z [mm] , rx ry rz [rad]; units N/mm | N/rad ; N/rad | N·mm/rad")
    rows = [[LABELS[i]] + [f"{v: .5e}" for v in k.platform[i]] for i in range(6)]
    print(c.table(rows, [""] + list(LABELS)))
    print()
    legs = [[f"{i + 1}", f"{a:.6g}", f"{b:.6g}"] for i, (a, b) in enumerate(zip(k.leg_axial, k.leg_lateral))]
    print(c.table(legs, ["leg", "axial [N/mm]", "lateral [N/mm]"]))
    return 0
