"""``elastokin fea ik`` and ``elastokin fea fk``: one pose or actuator set through an FEA solver."""

from __future__ import annotations

import numpy as np

from ..conventions import POSE_UNITS, actuator_labels, pose_labels
from . import _common as c

EPILOG = """\
pose: x y z (mm) rx ry rz (deg, fixed axes x then y then z, about P); actuators s1..s6 (mm).
ik: P held at the pose, sliders free along their rails (the paper's Table II FEA definition).
fk: sliders held at the given travel, platform free and unloaded.
rail force: the force each leg exerts on its slider along the rail, N, positive along the rail
direction (what the actuator holds; the models' rail_force).
--keep DIR keeps the solver deck and output (CalculiX: DIR/elastokin.inp, open it in cgx).
exit codes: 0 ok, 1 solver missing / failed / not converged, 2 malformed input.
"""


def register(sub):
    fea = sub.add_parser(
        "fea",
        help="check poses against a finite-element model (CalculiX or OpenSees)",
        description="Inverse or forward kinematics of the whole platform in an FEA solver.",
        epilog=EPILOG,
        formatter_class=c.formatter(),
    )
    fsub = fea.add_subparsers(dest="fea_command", metavar="ANALYSIS", required=True)
    ik = fsub.add_parser(
        "ik",
        help="pose (mm, deg) -> slider travel (mm), sliders free along their rails",
        epilog=EPILOG,
        formatter_class=c.formatter(),
    )
    ik.add_argument(
        "--pose",
        nargs=6,
        type=float,
        required=True,
        metavar=("X", "Y", "Z", "RX", "RY", "RZ"),
        help="mm, mm, mm, deg, deg, deg",
    )
    _common_args(ik)
    ik.set_defaults(handler=run_ik)
    fk = fsub.add_parser(
        "fk", help="slider travel (mm) -> pose (mm, deg), platform free", epilog=EPILOG, formatter_class=c.formatter()
    )
    fk.add_argument(
        "--actuators",
        nargs=6,
        type=float,
        required=True,
        metavar=("S1", "S2", "S3", "S4", "S5", "S6"),
        help="slider travel, mm",
    )
    _common_args(fk)
    fk.set_defaults(handler=run_fk)


def _common_args(p):
    c.add_platform_arg(p)
    p.add_argument(
        "--solver", choices=("calculix", "opensees"), default="calculix", help="FEA solver (default: calculix)"
    )
    p.add_argument("--linear", action="store_true", help="linear analysis (default: large deflection)")
    p.add_argument("--keep", metavar="DIR", default=None, help="keep the solver's work directory in DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def run_ik(args) -> int:
    from .. import fea

    platform = c.load_platform_arg(args)
    res = fea.inverse(platform, np.array(args.pose), solver=args.solver, nlgeom=not args.linear, keep=args.keep)
    return _report(args, platform, res, "inverse")


def run_fk(args) -> int:
    from .. import fea

    platform = c.load_platform_arg(args)
    res = fea.forward(platform, np.array(args.actuators), solver=args.solver, nlgeom=not args.linear, keep=args.keep)
    return _report(args, platform, res, "forward")


def _report(args, platform, res, analysis) -> int:
    if args.json:
        rec = {
            "model": res.model,
            "analysis": analysis,
            "platform": platform.name,
            "solver_version": res.solver_version,
            "units": {
                "pose": list(POSE_UNITS),
                "actuators": "mm",
                "rail_force": "N",
                "slider_force": "N",
                "max_von_mises": "MPa",
            },
            "pose": [c.json_number(v) for v in res.poses],
            "actuators": [c.json_number(v) for v in res.actuators],
            "rail_force": [c.json_number(v) for v in res.rail_force],
            "slider_force": res.slider_force.tolist(),
            "mesh": {
                "flexure_elements": res.mesh.spec.flexure_elements,
                "nodes": res.mesh.n_nodes,
                "elements": res.mesh.n_elements,
            },
            "wall_time": res.wall_time,
            "workdir": None if res.workdir is None else str(res.workdir),
        }
        if analysis == "forward":
            rec["max_von_mises"] = [[c.json_number(v) for v in row] for row in res.max_von_mises]
            rec["fit_residual"] = c.json_number(res.fit_residual)
        c.print_json(rec)
        return 0
    print(
        f"FEA {analysis} kinematics · {res.model} ({res.solver_version}) · platform {platform.name} · "
        f"{res.wall_time:.1f} s"
    )
    headers = pose_labels() + actuator_labels()
    print(c.table([list(res.poses) + list(res.actuators)], headers))
    print(
        "rail force, chain on slider along the rail (+ along its direction) [N]: "
        + "  ".join(f"{v:.6f}" for v in res.rail_force)
    )
    if analysis == "forward":
        print(
            "max von Mises per leg, lower/upper flexure [MPa]: "
            + "  ".join(f"{a:.1f}/{b:.1f}" for a, b in res.max_von_mises)
        )
    if res.workdir is not None:
        print(f"work directory kept: {res.workdir}")
    return 0
