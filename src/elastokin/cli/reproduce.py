"""``elastokin reproduce``: rerun the paper's Sections IV–V and write the report."""

from __future__ import annotations

import sys
import time
from pathlib import Path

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
    p.add_argument("--quick", action="store_true",
                   help="skip FEA: use CalculiX results cached in DIR by an earlier run, else model-only")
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
    out.mkdir(parents=True, exist_ok=True)
    progress = Progress(total_hint=6 if args.quick else 16)
    results = reproduce(platform, quick=args.quick, cache_dir=out, progress=progress)
    progress("writing report")
    path = write_report(results, out, platform)
    progress.close()
    t2 = results["table2"]
    lin = max(abs(a - b) for r in t2 for a, b in zip(r["linear"], r["paper_elastokinematic"])) * 1e3
    print(f"Table II: LinearModel vs paper elastokinematic column, max {lin:.3f} µm")
    if "calculix_nlgeom" in t2[0]:
        nl = max(abs(a - b) for r in t2 for a, b in zip(r["nonlinear_free_sliders"], r["calculix_nlgeom"])) * 1e3
        print(f"Table II: NonlinearModel (free sliders) vs CalculiX NLGEOM, max {nl:.3f} µm")
    mx = results["circle"]["max_error_um"]
    print(f"circle r = 6 mm: track error with linear inputs x {mx['linear']['x']:.2f} µm, y {mx['linear']['y']:.2f} µm; "
          f"with nonlinear inputs x {mx['nonlinear']['x']:.1e} µm, y {mx['nonlinear']['y']:.1e} µm")
    print(f"report: {path.resolve()}")
    return 0
