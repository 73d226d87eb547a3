"""``elastokin reproduce``: rerun the paper's Sections IV–V and write the report."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..errors import ConfigError
from . import _common as c


def register(sub):
    p = sub.add_parser(
        "reproduce",
        help="rerun the paper (Table II, forward check, circle, experiment) and write an HTML report",
        description="Reproduce Hou, Luo & Zhang's Sections IV-V on a platform: Table II, the forward check "
        "(Figs. 6-7), the 6 mm circular track (Figs. 8-9), the experiment (Figs. 13-16), flexure stresses and "
        "stiffness, with the linear, rigid and nonlinear models and CalculiX. Writes DIR/report.html "
        "(self-contained), figures (PNG, SVG), results.json and CSV tables. Units: mm, deg, µm, MPa.",
        formatter_class=c.formatter(),
    )
    c.add_platform_arg(p)
    p.add_argument("--out", default="out/reproduce", metavar="DIR", help="output directory (default out/reproduce)")
    p.add_argument(
        "--quick",
        action="store_true",
        help="run no FEA: use CalculiX results cached in DIR/fea_cache.json for the same inputs, "
        "platform, mesh, solver settings and code, else leave those columns out",
    )
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="ignore DIR/fea_cache.json and rerun every CalculiX batch (the cache is rewritten)",
    )
    p.add_argument(
        "--no-calibration",
        action="store_true",
        help="leave out section 7 (the paper's experiment on an as-built platform, calibrated; ≈ 30 s)",
    )
    p.add_argument(
        "--no-views", action="store_true", help="write no 3-D views (view-x6.html, view-circle.html; ≈ 30 s)"
    )
    p.set_defaults(handler=run)


class Progress:
    """A one-line progress bar on stderr (plain lines when stderr is not a terminal)."""

    def __init__(self, total_hint=12):
        self.count = 0
        self.total = total_hint
        self.t0 = time.perf_counter()
        self.tty = sys.stderr.isatty()

    def __call__(self, label):
        self.count += 1
        self.total = max(self.total, self.count)
        done = int(30 * self.count / self.total)
        line = f"[{'#' * done}{'.' * (30 - done)}] {self.count:2d}/{self.total} {time.perf_counter() - self.t0:6.1f} s  {label}"
        if self.tty:
            print("\r" + line.ljust(110), end="", file=sys.stderr, flush=True)
        else:
            print(line, file=sys.stderr, flush=True)

    def close(self):
        if self.tty:
            print(file=sys.stderr)


def run(args) -> int:
    from ..reproduce import reproduce
    from ..report import write_report

    platform = c.load_platform_arg(args)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise ConfigError(
            f"--out {out} is (or lies inside) a file, not a folder; give a folder (it is created)"
        ) from None
    progress = Progress(total_hint=6 if args.quick else 16)
    results = reproduce(
        platform,
        quick=args.quick,
        use_cache=not args.no_cache,
        cache_dir=out,
        progress=progress,
        calibration=not args.no_calibration,
    )
    progress("writing report" + ("" if args.no_views else " and 3-D views"))
    path = write_report(results, out, platform, views=not args.no_views)
    progress.close()
    for line in summary_lines(results):
        print(line)
    print(f"report: {path.resolve()}")
    return 0


def summary_lines(results) -> list[str]:
    """The closing summary: the independent figures first, each tagged with its evidence."""
    lines = []
    t2 = results["table2"]
    um = 1e3
    lin = max(abs(a - b) for r in t2 for a, b in zip(r["linear"], r["paper_elastokinematic"])) * um
    lines.append(f"Table II: LinearModel vs the paper's elastokinematic column, max {lin:.3f} µm [independent]")
    if "calculix_nlgeom" in t2[0]:
        nl = max(abs(a - b) for r in t2 for a, b in zip(r["nonlinear_free_sliders"], r["calculix_nlgeom"])) * um
        lines.append(f"Table II: NonlinearModel (free sliders) vs CalculiX NLGEOM, max {nl:.3f} µm [independent]")
    circle = results["circle"]
    fea = circle.get("calculix_nlgeom") or {}
    for name in ("nonlinear", "linear"):
        if name in fea:
            m = fea[name]["max_error_um"]
            lines.append(
                f"circle r = 6 mm, {name} inputs, CalculiX NLGEOM at {len(fea[name]['angle_deg'])} points: "
                f"max track error x {m['x']:.3g} µm, y {m['y']:.3g} µm [independent]"
            )
    paper = circle["paper_max_error_um"]["elastokinematic"]
    lines.append(f"circle: the paper reports x {paper['x']} µm, y {paper['y']} µm for its model [independent]")
    if not fea:
        m = circle["max_error_um"]["linear"]
        lines.append(
            f"circle: linear inputs through the nonlinear model, x {m['x']:.3g} µm, y {m['y']:.3g} µm "
            "[model-vs-model; no CalculiX in this run]"
        )
    own = max(circle["ik_fk_residual_um"].values())
    lines.append(f"circle: nonlinear IK through its own FK to {own:.1e} µm (solver tolerance) [self-consistency]")
    exp = results["experiment"]
    x6 = next(m for m in exp["moves"] if m["axis"] == "x" and m["commanded"] == 6.0)
    lines.append(
        f"experiment x = 6 mm: measured {x6['paper_error_um']:+.1f} µm [independent]; the linear model's "
        f"inputs predict {x6['error_um']['linear']:+.0f} µm on the nominal platform [model-vs-model]"
    )
    st = results["stresses"].get("calculix_nlgeom")
    if st:
        lines.append(
            f"flexure stresses along the circle vs CalculiX NLGEOM: {st['max_abs_diff_MPa']:.2f} MPa "
            f"({100 * st['max_diff_of_peak']:.2f} % of the peak) [independent]"
        )
    cal = results.get("calibration")
    if cal:
        lines.append(
            f"calibration: an as-built platform missing x = 6 mm by {cal['error_before_um'][-1]:.1f} µm "
            f"(the paper: 19.8 µm) misses by {max(cal['error_after_um']):.3f} µm after calibration from "
            f"{cal['measurements']} x-only readings [model-vs-model]"
        )
    sources = {}
    for col in (results.get("fea") or {}).values():
        sources[col["source"]] = sources.get(col["source"], 0) + 1
    if sources:
        lines.append(
            "FEA columns: "
            + "; ".join(f"{n} {s}" for s, n in sources.items())
            + " (per column and when computed: the report's header)"
        )
    return lines
