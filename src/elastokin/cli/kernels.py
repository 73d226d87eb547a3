"""``elastokin compile``: compile the model kernels into numba's cache ahead of the first call."""

from __future__ import annotations

import time

from . import _common as c


def register(sub):
    p = sub.add_parser(
        "compile",
        help="compile the model kernels once, ahead of the first call (what `make setup` does)",
        description="Compile (or load from numba's on-disk cache) every kernel the models use, so that "
        "the first nonlinear call of every later process takes about a second instead of 15-35 s. "
        "Run it once after `pip install`; it is needed again only after an upgrade of elastokin or numba. "
        "A platform with rectangular (leaf) sections has kernels of its own: name it with --platform.",
        formatter_class=c.formatter(),
    )
    p.add_argument(
        "--shear", action="store_true", help="also the kernels of the shear-deformable rods (--shear), about 25 s more"
    )
    c.add_platform_arg(p)
    p.set_defaults(handler=run)


def run(args) -> int:
    platform = c.load_platform_arg(args)
    from ..models._warm import warm  # imported here: the CLI starts without numba

    for shear in (False, True) if args.shear else (False,):
        start = time.perf_counter()
        warm(shear=shear, platform=platform)
        print(f"kernels{' (shear)' if shear else ''} compiled or loaded in {time.perf_counter() - start:.1f} s")
    return 0
