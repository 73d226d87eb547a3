"""Honest failure of the forward solvers (scripts/fk_grid_sweep.py): on a grid of slider inputs
covering the stroke box and beyond (±15 mm on a ±12 mm stroke), every point either converges —
and the inverse of the answer gives the inputs back to 1e-9 mm (or, where the inverse cannot
solve that pose, continuation from home ends at the same answer to 1e-6; where neither gets
through, the point is counted ``unverified``) — or carries a non-ok status with a reason.  None is
a proven wrong branch (an inverse or a continuation that solves and lands elsewhere).

Default suite: 4^6 = 4096 points for the rigid and linear models, 3^6 = 729 for the nonlinear
one (its failed points cost up to 64 continuation sub-steps each).  Slow: 7^6 = 117649 points
per model (docs/nonlinear.md, "Honest failure").
"""

import importlib.util
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import elastokin as ek

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "fk_grid_sweep.py"
_spec = importlib.util.spec_from_file_location("fk_grid_sweep", SCRIPT)
sweep_script = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("fk_grid_sweep", sweep_script)  # its dataclass looks its module up
_spec.loader.exec_module(sweep_script)


def _check(result, points):
    counts = result.counts
    assert sum(counts.values()) == points
    assert result.honest, f"{result.model}: {counts}, wrong-branch inputs {result.wrong_branch_inputs[:5]}"
    assert result.unexplained == 0
    assert result.worst_roundtrip <= sweep_script.ROUNDTRIP_TOL
    solved = counts.get(sweep_script.CONVERGED, 0) + counts.get(sweep_script.BY_CONTINUATION, 0)
    assert solved > 0  # the grid reaches the solvers' converging region (home is on it)


@pytest.mark.parametrize("name, points", [("rigid", 4), ("linear", 4), ("nonlinear", 3)])
def test_fk_grid_is_honest(platform, name, points):
    grid = sweep_script.stroke_grid(platform, points)
    assert np.abs(grid).max() == pytest.approx(15.0)  # beyond the ±12 mm stroke
    result = sweep_script.sweep(ek.MODELS[name](platform), grid)
    _check(result, len(grid))
    if name != "linear":  # the corners of the box are beyond what the legs assemble
        assert counts_failed(result) > 0


def counts_failed(result):
    solved = (
        sweep_script.CONVERGED,
        sweep_script.BY_CONTINUATION,
        sweep_script.BY_IK_PATH,
        sweep_script.BY_IK_SEED,
        sweep_script.UNVERIFIED,
    )
    return sum(v for k, v in result.counts.items() if k not in solved)


def test_grid_contains_home_and_every_corner(platform):
    grid = sweep_script.stroke_grid(platform, 3)
    assert len(grid) == 3**6 and (np.abs(grid).sum(axis=1) == 0).sum() == 1
    assert (np.abs(grid) == 15.0).all(axis=1).sum() == 2**6


def test_continuation_check_tells_branches_apart(platform):
    """The continuation check accepts the forward answer and refuses a pose 1 µm off (tolerance 1e-6 mm)."""
    model = ek.NonlinearModel(platform)
    s = np.array([2.0, -1.5, 1.0, -0.5, 1.5, -1.0])
    pose = model.forward(s, check_limits=False)
    assert sweep_script._continuation_agrees(model, s, pose) is True
    assert sweep_script._continuation_agrees(model, s, pose + np.r_[0.0, 0.0, 1e-3, 0, 0, 0]) is False
    far = np.full(6, 40.0)  # no continuation gets there: undecided
    assert sweep_script._continuation_agrees(model, far, np.zeros(6)) is None


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rigid", "linear", "nonlinear"])
def test_fk_dense_grid_is_honest(platform, name):
    grid = sweep_script.stroke_grid(platform, 7)
    assert len(grid) >= 10**5
    model = ek.MODELS[name](platform)
    parts = [sweep_script.sweep(model, grid[lo : lo + 20_000]) for lo in range(0, len(grid), 20_000)]
    _check(sweep_script.merge(parts), len(grid))


def test_inverse_on_the_batch_branch_tells_answers_apart(platform):
    """``ik_on_branch``: the forward answers of a warm-started chain are given back by the inverse
    along the same chain to 1e-9 mm (``ik-path-verified``); a pose 1 µm off the answer is not
    accepted (the replayed forward solve ends elsewhere: ``unverified``)."""
    model = ek.NonlinearModel(platform)
    acts = np.array([[1.0, 0, 0, 0, 0, 0], [2.0, 0.5, 0, 0, 0, 0], [3.0, 1.0, 0, 0, 0, 0.5], [40.0] * 6])
    fk = model.solve_forward(acts, check_limits=False)
    ok = np.asarray(fk.status == ek.Status.OK)
    assert ok.tolist() == [True, True, True, False]
    chains = sweep_script.warm_chain(acts, ok, [0, 1, 2])
    for k, chain in chains.items():
        assert chain[-1] == k and ok[chain].all()
        check = sweep_script.ik_on_branch(model, acts, chain, fk.poses[k])
        assert check["outcome"] == sweep_script.BY_IK_PATH and check["ik_error"] <= sweep_script.ROUNDTRIP_TOL
        assert 1 < check["cond"] < 1e3  # a well-conditioned forward map near home
    off = sweep_script.ik_on_branch(model, acts, chains[2], fk.poses[2] + np.r_[0.0, 0.0, 1e-3, 0, 0, 0])
    assert off["outcome"] == sweep_script.UNVERIFIED
    # the --details summary of such points (stress against yield, conditioning, chain lengths)
    points = [dict(max_stress=100.0, **check), dict(max_stress=3000.0, **off)]
    text = sweep_script.format_branch_points(platform, [SimpleNamespace(model="nonlinear", branch_points=points)])
    assert "yield strength 1000 MPa" in text and "nonlinear unverified: 1 points" in text and "3.0-3.0 x yield" in text
