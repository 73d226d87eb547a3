"""Workspace: mirror symmetry of slices, agreement with the checks, maximum travel by bisection."""

import numpy as np
import pytest

import elastokin as ek

from .test_motion_limits import with_strength


@pytest.fixture(scope="module")
def strong(platform):
    return with_strength(platform, yield_strength=1000.0)


@pytest.fixture(scope="module")
def stroke_only(platform):
    """No material strengths: only the stroke (and solvability) limit the travel."""
    return with_strength(platform)


@pytest.mark.parametrize("model", ["linear", "rigid"])
def test_xy_slice_is_mirror_symmetric(strong, model):
    """Mirror about the xz-plane (legs 1↔6, 2↔5, 3↔4): y → −y at a mirror-symmetric orientation (ry only)."""
    ws = ek.workspace(
        strong,
        axes=("x", "y"),
        ranges=((-14, 14), (-14, 14)),
        shape=(41, 41),
        at=[0, 0, 1.0, 0, 2.0, 0],
        model=model,
        safety_factor=1.5,
    )
    assert 0.1 < ws.fraction < 0.9
    np.testing.assert_array_equal(ws.feasible, ws.feasible[:, ::-1])
    np.testing.assert_array_equal(ws.limiting, ws.limiting[:, ::-1])
    for name, m in ws.check.margins.items():
        np.testing.assert_allclose(m, m[:, ::-1], atol=1e-9, err_msg=name)
    if model == "linear":
        assert {"stroke", "stress"} <= set(ws.limiting.ravel())  # both limits shape this slice


def test_rotation_slice_is_mirror_symmetric(platform):
    """Under the mirror rx → −rx, rz → −rz: an rx–rz slice is point-symmetric."""
    ws = ek.workspace(platform, axes=("rx", "rz"), ranges=((-30, 30), (-30, 30)), shape=(31, 31), model="rigid")
    assert 0.05 < ws.fraction < 0.95
    np.testing.assert_array_equal(ws.feasible, ws.feasible[::-1, ::-1])


def test_slice_agrees_with_check(platform):
    ws = ek.workspace(platform, axes=("x", "z"), ranges=((-10, 10), (-5, 5)), shape=(7, 5), model="linear")
    assert ws.poses.shape == (7, 5, 6)
    np.testing.assert_array_equal(ws.poses[3, 4], [0, 0, 5, 0, 0, 0])
    direct = ek.check(platform, ws.poses.reshape(-1, 6), model="linear")
    np.testing.assert_array_equal(ws.feasible.ravel(), direct.ok)


def test_max_travel_bisects_onto_the_limit(stroke_only):
    platform = stroke_only
    tol = 1e-7
    tr = ek.max_travel(
        platform,
        np.zeros(6),
        [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, -1, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0]],
        model="linear",
        tolerance=tol,
    )
    assert tr.bounded.all() and list(tr.limiting) == ["stroke"] * 4
    assert tr.distance[1] == pytest.approx(tr.distance[2], abs=2 * tol)  # mirror symmetry
    inside = ek.check(platform, tr.end, model="linear")
    outside = ek.check(platform, tr.end + 2 * tol * tr.directions, model="linear")
    assert inside.ok.all() and not outside.ok.any()
    # along x the first slider to hit its stroke is the exact linear limit
    model = ek.LinearModel(platform)
    s_per_mm = np.abs(model.inverse([1.0, 0, 0, 0, 0, 0]))
    assert tr.distance[0] == pytest.approx(12.0 / s_per_mm.max(), abs=2 * tol)


def test_max_travel_from_an_unreachable_start_is_zero(stroke_only):
    tr = ek.max_travel(stroke_only, [20.0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0], model="linear")
    assert tr.distance[0] == 0.0 and tr.limiting[0] == "stroke"


def test_plot_files(tmp_path, strong):
    pytest.importorskip("matplotlib")
    ws = ek.workspace(strong, shape=(21, 21), model="linear", safety_factor=2.0)
    ws.plot(tmp_path / "ws.png")
    assert (tmp_path / "ws.png").stat().st_size > 1000


@pytest.mark.slow
def test_200x200_nonlinear_slice_with_stress(strong):
    """A 4·10⁴-pose slice through the nonlinear model (its speed is a ``make bench`` matter)."""
    model = ek.MODELS["nonlinear"](strong)
    ws = ek.workspace(strong, shape=(200, 200), model=model, safety_factor=2.0)
    assert "stress" in ws.check.checked
    np.testing.assert_array_equal(ws.feasible, ws.feasible[:, ::-1])
