"""The README's commands with ``--model nonlinear`` (ik, fk, check, trajectory) and ``fea fk``.

Each command's numbers are checked against the library (the CLI is a thin layer over it) and,
for ``fea fk``, against the nonlinear model's rail forces (the FEA's independent answer, under
the same name and sign).
"""

import json

import numpy as np
import pytest

import elastokin as ek
from elastokin.cli import main

X6 = [6.0, 0.0, 0.0, 0.0, 0.0, 0.0]


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _args(values):
    return [repr(float(v)) for v in values]


@pytest.fixture(scope="module")
def model(platform):
    return ek.NonlinearModel(platform)


def test_ik_and_fk_nonlinear(capsys, model):
    code, out, err = run(["ik", "--pose", *_args(X6), "--model", "nonlinear", "--json"], capsys)
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["model"] == "nonlinear"
    res = model.solve_inverse(X6)
    np.testing.assert_allclose(data["actuators"], res.actuators, atol=1e-12)
    np.testing.assert_allclose(data["rail_force"], res.extras["rail_force"], atol=1e-12)
    np.testing.assert_allclose(data["flexure_stress"], res.extras["flexure_stress"], atol=1e-12)
    assert data["units"]["rail_force"].startswith("N") and data["units"]["flexure_stress"].startswith("MPa")
    # the large-deflection inputs, not the linear ones: s2 = 0.291 mm (equilibrium IK; the linear
    # model: 0.582 mm)
    assert data["actuators"][1] == pytest.approx(0.2912, abs=1e-3)
    code, out, _ = run(["fk", "--actuators", *_args(data["actuators"]), "--model", "nonlinear", "--json"], capsys)
    assert code == 0
    np.testing.assert_allclose(json.loads(out)["pose"], X6, atol=1e-9)  # mm, deg: IK∘FK, Newton tolerance


def test_check_nonlinear_stress_margin(capsys, platform, model):
    pose = [0.0, 0.0, 6.0, 0.0, 0.0, 0.0]
    code, out, _ = run(["check", "--pose", *_args(pose), "--model", "nonlinear", "--json"], capsys)
    data = json.loads(out)
    assert data["model"] == "nonlinear" and "stress" in data["checked"]
    res = ek.check(platform, [pose], model=model)
    assert code == (0 if res.passed else 3) and data["passed"] == res.passed
    stress = model.solve_inverse(pose).extras["flexure_stress"]
    allowable = res.margins["stress"][0] + stress.max()  # margin = allowable − stress at the worst flexure
    assert data["poses"][0]["margins"]["stress"] == pytest.approx(res.margins["stress"][0], abs=1e-9)
    assert allowable == pytest.approx(platform.legs[0].lower_flexure.material.yield_strength / 1.5, rel=1e-9)


def test_trajectory_nonlinear_csv(tmp_path, capsys, model):
    out = tmp_path / "track.csv"
    code, _, err = run(
        [
            "trajectory",
            "circle",
            "--radius",
            "6",
            "--plane",
            "xy",
            "--rate",
            "200",
            "--model",
            "nonlinear",
            "-o",
            str(out),
        ],
        capsys,
    )
    assert code == 0, err
    lines = out.read_text().splitlines()
    assert lines[0] == "t,x,y,z,rx,ry,rz,s1,s2,s3,s4,s5,s6"
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    rows = table[:: max(1, len(table) // 7)]
    np.testing.assert_allclose(rows[:, 7:], model.inverse(rows[:, 1:7], check_limits=False), atol=1e-8)
    assert np.hypot(table[:, 1], table[:, 2]).max() == pytest.approx(6.0, abs=1e-6)


@pytest.mark.fea
def test_fea_fk_rail_force_sign_matches_the_model(capsys, platform, model):
    s = model.inverse(X6)
    code, out, err = run(["fea", "fk", "--actuators", *_args(s), "--solver", "opensees", "--json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["model"] == "opensees-nlgeom" and data["units"]["rail_force"] == "N"
    own = model.solve_forward(s)
    # the FEA's rail force is the model's quantity with the model's sign: 0.03 N, the tolerance of
    # tests/test_stress_rail_vs_fea.py
    np.testing.assert_allclose(data["rail_force"], own.extras["rail_force"], atol=0.03)
    np.testing.assert_allclose(data["pose"][:3], X6[:3], atol=1e-3)  # 1 µm
    np.testing.assert_allclose(np.sum(data["slider_force"], axis=0), 0.0, atol=1e-6)  # unloaded platform
