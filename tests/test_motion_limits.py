"""Limit checks: a pose just inside and just outside each limit, margins, notes, batches."""

import tomllib

import numpy as np
import pytest

import elastokin as ek
from elastokin.motion.limits import CONSTRAINTS

from .conftest import random_poses

#: relative step across a limit; far above round-off (1e-16) of the models' closed forms
EPS = 1e-9


def with_strength(platform, yield_strength=None, fatigue_strength=None):
    """The platform with the flexure material's strengths (MPa) replaced; None leaves one unset."""
    data = tomllib.loads(platform.to_toml())
    mat = data["materials"]["beryllium_bronze"]
    mat.pop("yield_strength", None)
    mat.pop("fatigue_strength", None)
    if yield_strength is not None:
        mat["yield_strength"] = yield_strength
    if fatigue_strength is not None:
        mat["fatigue_strength"] = fatigue_strength
    return ek.platform_from_dict(data, source="test")


@pytest.fixture(scope="module")
def strong(platform):
    return with_strength(platform, yield_strength=1000.0, fatigue_strength=400.0)


def stress_models():
    """Every registered model that reports flexure stresses."""
    p = ek.load_platform()
    names = [n for n, cls in ek.MODELS.items() if "flexure_stress" in cls(p).solve_inverse(np.zeros(6)).extras]
    assert "linear" in names
    return names


def test_stroke_just_inside_and_outside(platform):
    platform = with_strength(platform)  # stroke alone: s1 = 12 mm overloads the flexures otherwise
    model = ek.LinearModel(platform)
    hi = platform.strokes[0, 1]
    target = np.zeros(6)
    target[0] = hi
    pose = model.forward(target)  # s1 exactly at its limit, the others at 0
    res = ek.check(platform, [pose * (1 - EPS), pose * (1 + EPS)], model=model)
    assert res.ok.tolist() == [True, False]
    v = res.violations
    assert len(v) == 1 and v[0].constraint == "stroke" and v[0].index == 1 and v[0].quantity == "slider 1 travel"
    assert v[0].limit == hi and v[0].margin == pytest.approx(-hi * EPS, rel=1e-5)
    assert res.margins["stroke"][0] == pytest.approx(hi * EPS, rel=1e-5)


def test_solvability_just_inside_and_outside(platform):
    """Rigid legs: lifting P far enough leaves a leg too short; bisect on the model's own status."""
    model = ek.RigidModel(platform)
    lo, hi = 0.0, 200.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        ok = model.solve_inverse([[0, 0, mid, 0, 0, 0]], check_limits=False).status[0] == "ok"
        lo, hi = (mid, hi) if ok else (lo, mid)
    res = ek.check(platform, [[0, 0, lo * (1 - EPS), 0, 0, 0], [0, 0, hi * (1 + EPS), 0, 0, 0]], model=model)
    assert not res.violated["solvable"][0] and res.violated["solvable"][1]
    assert res.violated["stroke"][0]  # long beyond the stroke, but solvable
    bad = [v for v in res.violations if v.index == 1]
    assert [v.constraint for v in bad] == ["solvable"] and "too short" in bad[0].detail
    assert res.limiting.tolist() == ["stroke", "solvable"]


@pytest.mark.parametrize("allowable, strength", [("yield", 1000.0), ("fatigue", 400.0)])
def test_stress_just_inside_and_outside(strong, allowable, strength):
    model = ek.LinearModel(strong)  # linear stresses are homogeneous of degree 1 in the pose
    d = np.array([0.3, -0.2, 0.1, 0.2, 0.1, -0.3])
    sigma = ek.check(strong, d, model=model).stress.max()
    sf = 2.0
    scale = strength / sf / sigma
    res = ek.check(
        strong, [d * scale * (1 - EPS), d * scale * (1 + EPS)], model=model, allowable=allowable, safety_factor=sf
    )
    assert "stress" in res.checked and not res.violated["stroke"].any()
    assert res.ok.tolist() == [True, False]
    v = res.first_violation
    assert v.constraint == "stress" and v.limit == pytest.approx(strength / sf)
    assert v.margin == pytest.approx(-strength / sf * EPS, rel=1e-4)
    assert "flexure" in v.quantity and v.unit == "MPa"


def test_actuator_velocity_just_inside_and_outside(platform):
    model = ek.LinearModel(platform)
    vmax, dt = 2.0, 1e-3
    target = np.zeros(6)
    target[2] = vmax * dt
    step = model.forward(target)
    for factor, expect in ((1 - EPS, True), (1 + EPS, False)):
        res = ek.check(platform, [np.zeros(6), step * factor], model=model, times=[0.0, dt], actuator_velocity=vmax)
        assert res.passed is expect
        assert res.margins["actuator_velocity"][0] == pytest.approx(vmax * EPS * (1 if expect else -1), rel=1e-4)
    assert res.first_violation.quantity == "slider 3 speed" and res.first_violation.time == 0.0


def test_all_violations_reported_together(strong):
    model = ek.LinearModel(strong)
    res = ek.check(strong, [[0, 0, 0, 0, 0, 0], [15.0, 0, 0, 0, 0, 0]], model=model, safety_factor=2.0)
    kinds = [v.constraint for v in res.violations]
    assert kinds == ["stroke", "stress"] and all(v.index == 1 for v in res.violations)
    msg = res.error_message()
    assert "stroke" in msg and "stress" in msg and "margin" in msg
    with pytest.raises(ek.LimitError, match="2 limit violation"):
        res.raise_if_violated()


def test_config_without_strengths_says_stress_limit_not_set(platform):
    platform = with_strength(platform)
    assert platform.legs[0].lower_flexure.material.yield_strength is None
    res = ek.check(platform, np.zeros(6), model="linear")
    assert "stress" not in res.checked and res.passed
    assert any("stress limit not set" in n and "yield_strength" in n for n in res.notes)


def test_model_without_stresses_says_so(platform):
    res = ek.check(with_strength(platform, 1000.0), np.zeros(6), model="rigid")
    assert "stress" not in res.checked
    assert any("does not report flexure stresses" in n for n in res.notes)


def test_batch_equals_scalar_and_shapes(strong, rng):
    poses = random_poses(rng, 12, trans=10.0).reshape(3, 4, 6)
    res = ek.check(strong, poses, model="linear")
    assert res.ok.shape == (3, 4) and res.stress.shape == (3, 4, 6, 2)
    one = ek.check(strong, poses[2, 1], model="linear")  # a single pose: 0-d results
    assert one.ok.shape == () and one.actuators.shape == (6,)
    for name in res.checked[1:]:
        assert res.margins[name][2, 1] == pytest.approx(one.margins[name][()], rel=1e-12, abs=1e-12)
    assert res.ok[2, 1] == one.ok[()]


def test_frames_are_applied(platform):
    f = ek.Frames(pivot=[0, 0, 40.0])
    u = f.reference() + [0, 0, 0, 5.0, 0, 0]
    res = ek.check(platform, u, model="rigid", frames=f)
    np.testing.assert_allclose(res.poses, f.to_platform(u), atol=1e-15)


def test_default_model():
    expected = "nonlinear" if "nonlinear" in ek.MODELS else "linear"
    assert ek.check(ek.load_platform(), np.zeros(6)).model == expected


def test_malformed_inputs(platform):
    with pytest.raises(ek.ConfigError, match="times"):
        ek.check(platform, np.zeros((3, 6)), model="linear", actuator_velocity=1.0)
    with pytest.raises(ek.ConfigError, match="increasing"):
        ek.check(platform, np.zeros((3, 6)), model="linear", times=[0, 1, 1], actuator_velocity=1.0)
    with pytest.raises(ek.ConfigError, match="safety_factor"):
        ek.check(platform, np.zeros(6), model="linear", safety_factor=0)
    with pytest.raises(ek.ConfigError, match="unknown model"):
        ek.check(platform, np.zeros(6), model="nope")


def test_registered_stress_models_report_stress(strong):
    for name in stress_models():
        res = ek.check(strong, [[1.0, 0, 0, 0, 0, 0]], model=name)
        assert "stress" in res.checked and np.isfinite(res.margins["stress"]).all(), name
    assert set(CONSTRAINTS) == {"solvable", "stroke", "actuator_velocity", "stress"}
