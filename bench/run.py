#!/usr/bin/env python3
"""``make bench``: the speed table of every model, one core, and ``bench/results.json``.

Timing uses the standard library harness :mod:`timeit` (``Timer.repeat`` with ``number=1`` for
per-call latency distributions, ``Timer.autorange`` for batch throughput), after warm-up calls.
The Makefile pins every BLAS / OpenMP / numba pool to one thread.

Columns: single-pose latency (median and p99 over ≥ 1000 warm calls) and batch throughput
(poses/s) at batch sizes 1e3 and 1e6 (1e4 for iterative models). For the closed-form models the
batch rate is also given as a fraction of this machine's limits measured in the same run: memory
bandwidth (a large ``np.copyto``) and the flop rate of a NumPy matmul.
"""

from __future__ import annotations

import json
import os
import platform as _host
import sys
import timeit
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

import elastokin as ek

HERE = Path(__file__).resolve().parent
rng = np.random.default_rng(1)


@dataclass
class Row:
    model: str
    direction: str
    single_median_us: float
    single_p99_us: float
    batch: dict = field(default_factory=dict)  # batch size -> poses/s
    limit_fraction: dict = field(default_factory=dict)  # "bandwidth"/"flops" -> fraction at the largest batch
    note: str = ""


def latency(fn, arg, calls=2000):
    """Median and p99 of single warm calls, µs."""
    for _ in range(50):
        fn(arg)
    t = np.array(timeit.Timer(lambda: fn(arg)).repeat(repeat=calls, number=1)) * 1e6
    return float(np.median(t)), float(np.percentile(t, 99))


def throughput(fn, batch):
    """Poses per second for one call on a batch (best of 3 autoranged runs)."""
    fn(batch)
    timer = timeit.Timer(lambda: fn(batch))
    number, _ = timer.autorange()
    best = min(timer.repeat(repeat=3, number=number)) / number
    return batch.shape[0] / best


def machine_limits():
    """Memory bandwidth (bytes/s, read + write of a 400 MB copy) and matmul flop rate (flop/s)."""
    a = np.ones(50_000_000)
    b = np.empty_like(a)
    t = min(timeit.Timer(lambda: np.copyto(b, a)).repeat(repeat=5, number=1))
    bandwidth = 2 * a.nbytes / t
    n = 1500
    x, y = np.ones((n, n)), np.ones((n, n))
    t = min(timeit.Timer(lambda: x @ y).repeat(repeat=3, number=1))
    return bandwidth, 2 * n**3 / t


def poses_within(n, trans=3.0, rot=1.5):
    return np.hstack([rng.uniform(-trans, trans, (n, 3)), rng.uniform(-rot, rot, (n, 3))])


def closed_form_rows(platform, limits):
    bandwidth, flops = limits
    rows = []
    # bytes and flops per pose: (6 in + 6 out) doubles; the linear map is 36 multiply-adds
    cases = [
        ("linear", ek.LinearModel(platform), 96, 72, 96, 72),
        # rigid inverse: rotation matrix (≈ 40 flops) + 6 legs × (R p, dots, sqrt, divide ≈ 30)
        ("rigid", ek.RigidModel(platform), 96, 220, None, None),  # forward: iterative, no roofline
    ]
    for name, model, b_inv, f_inv, b_fwd, f_fwd in cases:
        poses = {n: poses_within(n) for n in (1000, 1_000_000)}
        acts = {n: model.inverse(p) for n, p in poses.items()}
        for direction, fn, data, per_bytes, per_flops in (
            ("inverse", model.inverse, poses, b_inv, f_inv),
            ("forward", model.forward, acts, b_fwd, f_fwd),
        ):
            sizes = (1000, 1_000_000)
            med, p99 = latency(fn, data[1000][0])
            row = Row(name, direction, med, p99, {n: throughput(fn, data[n]) for n in sizes})
            if per_bytes:
                rate = row.batch[sizes[-1]]
                row.limit_fraction = {"bandwidth": rate * per_bytes / bandwidth, "flops": rate * per_flops / flops}
            rows.append(row)
    return rows


def print_table(rows, limits, extra_lines=()):
    bw, fl = limits
    print(f"\nelastokin benchmark · {_host.processor() or _host.machine()} · python {sys.version.split()[0]} · "
          f"numpy {np.__version__} · one core (OMP/BLAS/numba threads = {os.environ.get('OMP_NUM_THREADS', '?')})")
    print(f"machine limits measured: memory bandwidth {bw / 1e9:.1f} GB/s, matmul {fl / 1e9:.1f} GFLOP/s\n")
    head = f"{'model':<24}{'dir':<9}{'single median':>14}{'p99':>10}  {'batch throughput [poses/s]':<40}{'of machine limit':>18}"
    print(head)
    print("-" * len(head))
    for r in rows:
        batch = ", ".join(f"{n:.0e}: {v:.3g}" for n, v in r.batch.items())
        frac = " ".join(f"{k[:2]} {v:.0%}" for k, v in r.limit_fraction.items())
        print(f"{r.model:<24}{r.direction:<9}{r.single_median_us:>11.1f} µs{r.single_p99_us:>7.1f} µs  {batch:<40}{frac:>18}")
        if r.note:
            print(f"{'':<33}{r.note}")
    for line in extra_lines:
        print(line)


def main() -> int:
    platform = ek.load_platform()
    limits = machine_limits()
    rows = closed_form_rows(platform, limits)
    print_table(rows, limits)
    out = {
        "machine": {"processor": _host.processor(), "machine": _host.machine(), "python": sys.version.split()[0],
                    "numpy": np.__version__, "bandwidth_GBps": limits[0] / 1e9, "matmul_GFLOPs": limits[1] / 1e9},
        "rows": [asdict(r) for r in rows],
    }
    (HERE / "results.json").write_text(json.dumps(out, indent=2))
    print(f"\nwrote {HERE / 'results.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
