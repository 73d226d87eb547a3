#!/usr/bin/env python3
"""Honest failure of the forward solvers: FK of every model on a dense grid of slider inputs.

The grid covers the whole stroke box of the platform and a margin beyond it (by default ±15 mm
on a ±12 mm stroke: points outside the stroke, and, at the box's corners, outside the set of
inputs the legs can assemble at all).  Every point must end in one of two ways:

* ``converged`` — the status is ``ok`` and the inverse solve of the returned pose gives back
  the inputs to ``ROUNDTRIP_TOL`` (1e-9 mm): the forward solve found the assembly the inverse
  (continuous with home) describes, not another branch;
* a non-ok status with a non-empty reason (``unreachable``, ``not-converged``, ``singular``).

A point that reports ``ok`` but whose round trip misses is a *silent wrong branch*; the sweep
counts them (``wrong-branch``) and must find none.  Where the inverse solve itself fails at the
forward answer (large rotations, where the inverse's continuation from home does not reach), the
round trip cannot decide; the forward answer is then checked by continuation instead: the forward
solve stepped along ``t·s``, ``t = 1/16 … 1`` (each step warm-started from the previous one, a
:meth:`~elastokin.NonlinearModel.tracker`), must end within ``CONTINUATION_TOL`` of it
(``continuation-verified``; retried with 64 steps, the model's most sub-steps).  Where neither
gets through, the batch reached the point warm-started from the point solved before it (its
locality order, :func:`warm_chain`); the inverse is then checked on that branch
(:func:`ik_on_branch`): the inverse solved along the same chain of poses from home, each
warm-started from the one before, gives back the inputs to 1e-9 mm (``ik-path-verified``), or,
where it does not get through, the inverse seeded at the forward answer's state does
(``ik-seeded-verified``: the answer solves the inverse's equations at those inputs, i.e.
IK(FK(s)) = s on that branch).  Only a point where none of these solves is ``unverified``.  A point where the inverse *does* solve and gives other
inputs, or a continuation that gets through and ends elsewhere, is the proof of another branch:
``wrong-branch``.  Limits are not checked
(``check_limits=False``): the stroke is a different question from whether the solver is honest,
and an ``ok`` beyond the stroke is still checked by the round trip.

Run:  python scripts/fk_grid_sweep.py [--points 7] [--span 15] [--models rigid,linear,nonlinear]

It prints, per model, the number of points per outcome and the worst round-trip error.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field

import numpy as np

import elastokin as ek
from elastokin.models import MODELS

#: Round trip IK(FK(s)) must give back s to this, mm.  The forward solves close their equations
#: to 1e-10 (rigid: leg closure in mm; nonlinear: the Newton correction and closure residual),
#: and ∂s/∂(closure) ≈ 1/(n·e) ≈ 2 on this platform, so an honest solution misses by ≲ 1e-9 mm.
ROUNDTRIP_TOL = 1e-9
#: Continuation check, mm and deg: two converged solves (tolerance 1e-10) of one equilibrium agree
#: to ≈ 1e-9; another branch is millimetres away.
CONTINUATION_TOL = 1e-6
CONTINUATION_STEPS = (16, 64)

#: Outcome names: ``converged`` and ``wrong-branch`` for an ``ok`` status, the status otherwise.
CONVERGED, WRONG_BRANCH, BY_CONTINUATION, BY_IK_PATH, BY_IK_SEED, UNVERIFIED = (
    "converged",
    "wrong-branch",
    "continuation-verified",
    "ik-path-verified",
    "ik-seeded-verified",
    "unverified",
)


def stroke_grid(platform, points: int = 7, span: float | None = None) -> np.ndarray:
    """Every combination of ``points`` slider positions per leg, shape (points**6, 6), mm.

    Parameters
    ----------
    platform : Platform
    points : int
        Positions per slider, evenly spaced (odd: home is one of them).
    span : float, optional
        Half-width of the grid, mm (default: 1.25 × the largest stroke bound, so the grid
        reaches beyond the stroke).
    """
    if span is None:
        span = 1.25 * float(np.abs(platform.strokes).max())
    axis = np.linspace(-span, span, points)
    grids = np.meshgrid(*([axis] * 6), indexing="ij")
    return np.stack([g.reshape(-1) for g in grids], axis=1)


@dataclass
class SweepResult:
    """Counts of one model's sweep.

    Attributes
    ----------
    model : str
    counts : dict of str -> int
        Points per outcome (``converged``, ``wrong-branch``, or the non-ok status).
    worst_roundtrip : float
        Largest |IK(FK(s)) − s| over the converged points, mm.
    unexplained : int
        Non-ok points without a reason (must be 0).
    seconds : float
        Wall time of the forward solve (the round trip excluded), s.
    wrong_branch_inputs : ndarray, shape (k, 6)
        The inputs of the wrong-branch points (mm), for a regression example.
    """

    model: str
    counts: dict = field(default_factory=dict)
    worst_roundtrip: float = 0.0
    unexplained: int = 0
    seconds: float = 0.0
    wrong_branch_inputs: np.ndarray = field(default_factory=lambda: np.empty((0, 6)))
    #: The points decided on the batch's branch (or not at all): dicts with inputs, pose,
    #: outcome, max flexure stress (MPa), chain length and the FK Jacobian's condition number.
    branch_points: list = field(default_factory=list)

    @property
    def honest(self) -> bool:
        return self.counts.get(WRONG_BRANCH, 0) == 0 and self.unexplained == 0


def sweep(model, actuators) -> SweepResult:
    """Forward-solve ``actuators`` (n, 6) mm with ``model``; classify every point (see the module)."""
    t0 = time.perf_counter()
    fk = model.solve_forward(actuators, check_limits=False)
    seconds = time.perf_counter() - t0
    ok = np.asarray(fk.status == ek.Status.OK, dtype=bool)
    outcome = np.array([str(s) for s in fk.status], dtype=object)
    unexplained = int(sum(1 for k in np.flatnonzero(~ok) if not str(fk.reason[k]).strip()))
    worst = 0.0
    wrong = np.zeros(len(actuators), dtype=bool)
    branch_points = []
    if ok.any():
        ik = model.solve_inverse(fk.poses[ok], check_limits=False)
        err = np.abs(ik.actuators - actuators[ok]).max(axis=1)
        ik_failed = ~np.asarray(ik.status == ek.Status.OK, dtype=bool)
        miss = ~(err <= ROUNDTRIP_TOL) & ~ik_failed
        wrong[np.flatnonzero(ok)[miss]] = True
        fine = err[~miss & ~ik_failed]
        worst = float(fine.max()) if fine.size else 0.0
        outcome[ok] = CONVERGED
        branch = []
        for k in np.flatnonzero(ok)[ik_failed]:  # the round trip cannot decide: continuation may
            same = _continuation_agrees(model, actuators[k], fk.poses[k])
            outcome[k] = {True: BY_CONTINUATION, False: WRONG_BRANCH, None: UNVERIFIED}[same]
            wrong[k] = same is False
            if same is None and hasattr(model, "_run"):  # neither from home: the batch's own branch
                branch.append(k)
        if branch:
            chains = warm_chain(actuators, ok, branch)
            for k in branch:
                check = ik_on_branch(model, actuators, chains[k], fk.poses[k])
                outcome[k] = check["outcome"]
                wrong[k] = check["outcome"] == WRONG_BRANCH
                stress = fk.extras["flexure_stress"][k]
                branch_points.append(
                    dict(inputs=actuators[k], pose=fk.poses[k], max_stress=float(np.abs(stress).max()), **check)
                )
    outcome[wrong] = WRONG_BRANCH
    names, numbers = np.unique(outcome.astype(str), return_counts=True)
    return SweepResult(
        model=model.name,
        counts={str(k): int(v) for k, v in zip(names, numbers)},
        worst_roundtrip=worst,
        unexplained=unexplained,
        seconds=seconds,
        wrong_branch_inputs=actuators[wrong],
        branch_points=branch_points,
    )


def merge(parts) -> SweepResult:
    """One :class:`SweepResult` from the results of consecutive chunks of a grid."""
    counts = {}
    for r in parts:
        for k, v in r.counts.items():
            counts[k] = counts.get(k, 0) + v
    return SweepResult(
        model=parts[0].model,
        counts=counts,
        worst_roundtrip=max(r.worst_roundtrip for r in parts),
        unexplained=sum(r.unexplained for r in parts),
        seconds=sum(r.seconds for r in parts),
        wrong_branch_inputs=np.concatenate([r.wrong_branch_inputs for r in parts]),
        branch_points=[b for r in parts for b in r.branch_points],
    )


def warm_chain(actuators, ok, points) -> dict:
    """For each index in ``points``: the indices the nonlinear batch solved before it, back to the
    one it solved from home — the path its warm starts took, ending at the point.

    Replicates :meth:`NonlinearModel._run`: the batch is solved in :func:`locality_order`, in
    pieces of ``CHUNK`` points each starting from home; a point warm-starts from the one before
    it when that one converged (it may still restart from home: the replay decides).
    """
    from elastokin.models.nonlinear.batch import CHUNK, locality_order

    order = locality_order(actuators)
    order = np.arange(len(actuators)) if order is None else np.asarray(order)
    position = np.empty(len(order), dtype=int)
    position[order] = np.arange(len(order))
    chains = {}
    for k in points:
        j = int(position[k])
        start = j - j % CHUNK
        i = j
        while i > start and ok[order[i - 1]]:
            i -= 1
        chains[k] = order[i : j + 1]
    return chains


def _copy_state(state):
    """A deep copy of a solver state (named tuples and tuples of arrays), so that a trial solve
    started from it leaves the original untouched."""

    def dup(a):
        if isinstance(a, np.ndarray):
            return a.copy()
        if hasattr(a, "_fields"):  # a named tuple (SolverState, Workspace)
            return type(a)(*map(dup, a))
        if isinstance(a, tuple):
            return tuple(map(dup, a))
        return a

    return dup(state)


def ik_on_branch(model, actuators, chain, pose) -> dict:
    """The inverse at ``pose`` (the forward answer at ``actuators[chain[-1]]``) on the batch's branch.

    1. The forward solve replayed along ``chain`` (one state carried, as in the batch) must end
       at ``pose`` (within ``CONTINUATION_TOL``);
    2. ``ik-path-verified``: the inverse solved along the chain's forward poses, from home and
       each warm-started from the one before, gives back the inputs to ``ROUNDTRIP_TOL``;
    3. else ``ik-seeded-verified``: the inverse at ``pose`` seeded with the replayed forward state
       (its slider inputs, platform pose and leg wrenches) converges to the inputs to ``ROUNDTRIP_TOL``;
    4. else ``unverified``.

    Also the condition number of the forward Jacobian ∂(x, y, z, rx, ry, rz [rad])/∂s at the
    answer (central differences of 1e-4 mm, each warm-started from the answer's state).
    """
    from elastokin.models.nonlinear.newton import MODE_EQ, MODE_FK
    from elastokin.models.nonlinear.state import FACTORISED, SolverState, make_state

    s = actuators[chain[-1]]
    state = make_state()
    poses, codes, *_ = model._run(MODE_FK, np.ascontiguousarray(actuators[chain]), post=True, state=state)
    out = dict(chain=len(chain), outcome=UNVERIFIED, ik_error=np.nan, cond=np.nan)
    if codes.any() or not np.abs(poses[-1] - pose).max() <= CONTINUATION_TOL:
        out["replay"] = "failed"
        return out
    jac = np.empty((6, 6))
    for i in range(6):
        cols = []
        for h in (1e-4, -1e-4):
            trial = _copy_state(state)
            x = s.copy()
            x[i] += h
            got, c, *_ = model._run(MODE_FK, x[None], post=False, state=trial)
            cols.append(got[0] if not c.any() else np.full(6, np.nan))
        jac[:, i] = (cols[0] - cols[1]) / 2e-4
    jac[3:] = np.radians(jac[3:])
    out["cond"] = float(np.linalg.cond(jac)) if np.isfinite(jac).all() else np.inf
    ik, codes, *_ = model._run(MODE_EQ, np.ascontiguousarray(poses), post=True, state=make_state())
    if not codes.any():
        out["ik_error"] = float(np.abs(ik[-1] - s).max())
        if out["ik_error"] <= ROUNDTRIP_TOL:
            out["outcome"] = BY_IK_PATH
            return out
    seeded = _copy_state(state)
    seeded.ws.flags[FACTORISED] = 0
    seeded = SolverState(seeded.ws, seeded.s, seeded.t, seeded.Rp, seeded.lam, pose.copy(), np.ones(1, dtype=np.int64))
    ik, codes, *_ = model._run(MODE_EQ, pose[None].copy(), post=True, state=seeded)
    if not codes.any():
        err = float(np.abs(ik[0] - s).max())
        out["ik_error"] = err
        out["outcome"] = BY_IK_SEED if err <= ROUNDTRIP_TOL else WRONG_BRANCH
    return out


def _continuation_agrees(model, s, pose) -> bool:
    """The forward solve stepped from home along t·s ends at ``pose`` (mm, deg): True, False, or None
    when the continuation itself does not get through (16, then 64 steps)."""
    if not hasattr(model, "tracker"):  # rigid, linear: every solve starts from home
        return None
    for count in CONTINUATION_STEPS:
        tracker = model.tracker()
        try:
            end = [tracker.forward(t * s, check_limits=False) for t in np.linspace(0.0, 1.0, count + 1)[1:]][-1]
        except ek.ElastokinError:
            continue
        return bool(np.abs(np.asarray(end) - pose).max() <= CONTINUATION_TOL)
    return None


def format_table(results) -> str:
    outcomes = [
        CONVERGED,
        BY_CONTINUATION,
        BY_IK_PATH,
        BY_IK_SEED,
        UNVERIFIED,
        WRONG_BRANCH,
        "unreachable",
        "not-converged",
        "singular",
    ]
    header = ["model", "points"] + outcomes + ["worst |IK(FK(s))-s| (mm)", "FK time (s)"]
    rows = [header]
    for r in results:
        total = sum(r.counts.values())
        rows.append(
            [r.model, str(total)]
            + [str(r.counts.get(o, 0)) for o in outcomes]
            + [f"{r.worst_roundtrip:.2e}", f"{r.seconds:.1f}"]
        )
    widths = [max(len(row[j]) for row in rows) for j in range(len(header))]
    lines = [" | ".join(c.rjust(w) for c, w in zip(row, widths)) for row in rows]
    lines.insert(1, "-+-".join("-" * w for w in widths))
    return "\n".join(lines)


def format_branch_points(platform, results) -> str:
    """Per outcome of the points decided on the batch's branch: how many, their flexure stress
    against the yield strength, the FK Jacobian's conditioning, the warm-start chain lengths."""
    from elastokin.motion.limits import flexure_allowables

    yield_mpa = float(np.nanmin(flexure_allowables(platform, "yield", 1.0)[0]))
    lines = [f"points decided on the batch's branch (yield strength {yield_mpa:.0f} MPa):"]
    for r in results:
        by = {}
        for b in r.branch_points:
            by.setdefault(b["outcome"], []).append(b)
        for name, pts in sorted(by.items()):
            stress = np.array([b["max_stress"] for b in pts])
            cond = np.array([b["cond"] for b in pts])
            chain = np.array([b["chain"] for b in pts])
            err = np.array([b["ik_error"] for b in pts])
            lines.append(
                f"  {r.model} {name}: {len(pts)} points; max flexure stress {stress.min():.0f}-{stress.max():.0f} MPa "
                f"({stress.min() / yield_mpa:.1f}-{stress.max() / yield_mpa:.1f} x yield); cond(dq/ds) "
                f"{_finite_range(cond, '.3g')}; chain {chain.min()}-{chain.max()} solves; "
                f"worst |IK - s| {err[np.isfinite(err)].max() if np.isfinite(err).any() else float('nan'):.2e} mm"
            )
    return "\n".join(lines)


def _finite_range(values, spec) -> str:
    """``"min-max"`` of the finite values, ``"n/a"`` when there are none."""
    finite = values[np.isfinite(values)]
    return f"{finite.min():{spec}}-{finite.max():{spec}}" if finite.size else "n/a"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--platform", default="hou-6pss", help="built-in name or platform .toml (default hou-6pss)")
    ap.add_argument("--points", type=int, default=7, help="positions per slider (default 7: 7^6 = 117649 points)")
    ap.add_argument("--span", type=float, default=None, help="grid half-width, mm (default 1.25 x stroke)")
    ap.add_argument("--models", default="rigid,linear,nonlinear", help="comma-separated (default all three)")
    ap.add_argument("--chunk", type=int, default=20_000, help="points per forward call (default 20000)")
    ap.add_argument("--progress", action="store_true", help="the counts so far after each chunk")
    ap.add_argument("--shuffle", action="store_true", help="solve the grid in a random order (seed 18)")
    ap.add_argument(
        "--details", action="store_true", help="the points decided on the batch's branch: stress, conditioning"
    )
    args = ap.parse_args(argv)
    if args.points < 2 or args.points**6 > 5_000_000:
        print("fk_grid_sweep: error: --points must be between 2 and 13 (points**6 grid rows)", file=sys.stderr)
        return 2
    names = [m.strip() for m in args.models.split(",") if m.strip()]
    unknown = [m for m in names if m not in MODELS]
    if unknown:
        print(f"fk_grid_sweep: error: unknown model {unknown[0]!r}; choose from {', '.join(MODELS)}", file=sys.stderr)
        return 2
    platform = ek.load_platform(args.platform)
    grid = stroke_grid(platform, args.points, args.span)
    if args.shuffle:  # chunks in a random order: the counts after each chunk are a sample of the grid's
        grid = grid[np.random.default_rng(18).permutation(len(grid))]
    span = float(np.abs(grid).max())
    print(f"FK grid sweep · platform {platform.name} · {len(grid)} points ({args.points}^6) in ±{span:g} mm")
    results = []
    for name in names:
        model, parts = MODELS[name](platform), []
        for lo in range(0, len(grid), args.chunk):
            parts.append(sweep(model, grid[lo : lo + args.chunk]))
            if args.progress:
                done = merge(parts)
                print(f"  {name}: {min(lo + args.chunk, len(grid))} of {len(grid)} points: {done.counts}", flush=True)
        results.append(merge(parts))
    print(format_table(results))
    if args.details:
        print(format_branch_points(platform, results))
    return 0 if all(r.honest for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
