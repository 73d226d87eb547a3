"""``elastokin sweep tolerance|design``: tolerance and design sweeps, in-process or on Dask."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from . import _common as c

EPILOG = """\
execution: --cluster local starts a Dask LocalCluster (--workers processes of one thread,
default one per core) and closes it after; --cluster none runs in-process; --scheduler URL
uses a running Dask scheduler (tcp://host:8786).  Results never depend on which is used.
exit codes: 0 ok (failed variants are counted in 'failed' and kept in the file with their
status), 2 malformed input, 3 a commanded pose the nominal platform cannot reach, 1 solver failure.
"""

#: Default commanded poses (mm, deg): home, ±5 mm along x, y, z and ±2° about x, y, z.
DEFAULT_POSES = np.vstack([np.zeros(6)] + [s * a * np.eye(6)[j] for j, a in enumerate((5, 5, 5, 2, 2, 2))
                                           for s in (1.0, -1.0)])


def register(sub):
    p = sub.add_parser("sweep", help="tolerance and design sweeps (Dask or in-process), Parquet output",
                       description="Large sweeps of as-built or design variants, run on dask.distributed.",
                       epilog=EPILOG, formatter_class=c.formatter())
    kinds = p.add_subparsers(dest="kind", metavar="KIND", required=True)
    t = kinds.add_parser("tolerance", help="pose error of seeded as-built variants and which tolerance drives it",
                         description="Drive seeded as-built variants with the nominal model's inputs; report the "
                         "translational pose error at P (µm) and the share of its variance per tolerance "
                         "(first-order regression decomposition, docs/sweep.md).",
                         epilog=EPILOG, formatter_class=c.formatter())
    t.add_argument("--samples", type=int, required=True, metavar="N", help="number of as-built variants")
    t.add_argument("--seed", type=int, default=0, help="seed of the variants (default 0)")
    t.add_argument("--poses", metavar="FILE.csv", help="commanded poses, header x,y,z,rx,ry,rz (mm, deg); "
                   "default: home, ±5 mm along x, y, z, ±2° about x, y, z")
    for name, unit, default in (("joint", "mm", 0.010), ("rail", "deg", 0.02), ("length", "mm", 0.010),
                                ("diameter", "relative", 0.004)):
        t.add_argument(f"--{name}", type=float, nargs="+", metavar="SIGMA", default=[default],
                       help=f"σ of the {name} errors, {unit}: one value or six (legs 1-6) (default {default:g})")
    t.add_argument("--model", default="nonlinear", choices=("nonlinear", "linear", "rigid"),
                   help="model of the nominal inverse and each variant's forward (default nonlinear)")
    t.add_argument("--chunk-size", type=int, default=8, metavar="K", help="variants per Dask task (default 8)")
    _execution_args(t)
    t.add_argument("--output", metavar="FILE.parquet", help="one row per variant x pose, parameters in metadata")
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.add_argument("--plot", metavar="FILE.png", help="bar chart of the sensitivity shares")
    c.add_platform_arg(t)
    t.set_defaults(handler=run_tolerance)


def _execution_args(p):
    p.add_argument("--cluster", default="local", choices=("local", "none"),
                   help="'local': a Dask LocalCluster started for the run (default); 'none': in-process")
    p.add_argument("--scheduler", metavar="URL", help="address of a running Dask scheduler (overrides --cluster)")
    p.add_argument("--workers", type=int, metavar="K", help="local cluster workers (default: one per core)")
    p.add_argument("--progress", action="store_true", help="progress bar on stderr")


def _sigma(values, name):
    if len(values) not in (1, 6):
        raise ConfigError(f"--{name} takes one σ or six (legs 1-6), got {len(values)} values")
    return values[0] if len(values) == 1 else tuple(values)


def run_tolerance(args) -> int:
    from ..sweep import Tolerances, tolerance

    platform = c.load_platform_arg(args)
    tolerances = Tolerances(**{k: _sigma(getattr(args, k), k) for k in ("joint", "rail", "length", "diameter")})
    poses = c.read_csv(args.poses, c.POSE_COLUMNS) if args.poses else DEFAULT_POSES
    result = tolerance(platform, tolerances, poses, samples=args.samples, model=args.model, seed=args.seed,
                       cluster=None if args.cluster == "none" else "local", scheduler=args.scheduler,
                       workers=args.workers, chunk_size=args.chunk_size, output=args.output, progress=args.progress)
    if args.plot:
        _plot(result.sensitivity, args.plot)
    if args.json:
        doc = result.to_json()
        doc["error_um"] = {k: c.json_number(v) for k, v in doc["error_um"].items()}
        c.print_json(doc)
        return 0
    e = result.error_um
    print(f"tolerance sweep · {result.samples} variants x {len(result.poses)} poses · model {args.model} · "
          f"{result.engine} ({result.workers} workers) · {result.elapsed_s:.1f} s")
    print(f"  translational error at P: rms {e['rms']:.3f} µm, p95 {e['p95']:.3f} µm, max {e['max']:.3f} µm")
    if result.failed:
        print(f"  {result.failed} variant x pose rows did not solve (kept in the file with their status, "
              "left out of the statistics)")
    if result.sensitivity:
        print(c.table([[d["parameter"], f"{100 * d['share']:.1f} %"] for d in result.sensitivity[:10]],
                      ["tolerance", "share of error variance"]))
    else:
        print(f"  sensitivity: {result.sensitivity_note}")
    return 0


def _plot(sensitivity, path):
    if not sensitivity:
        raise ConfigError("--plot needs a sensitivity ranking; raise --samples (see the note without --plot)")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    top = sensitivity[:12]
    fig, ax = plt.subplots(figsize=(6, 0.35 * len(top) + 1.2))
    ax.barh([d["parameter"] for d in top][::-1], [100 * d["share"] for d in top][::-1])
    ax.set_xlabel("share of translational error variance, %")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
