"""``elastokin reproduce --quick``: the report's numbers against the API, and its completeness."""

import json
import math
import re

import numpy as np
import pytest

import elastokin as ek
from elastokin import paper
from elastokin.cli import main


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def results(report_dir):
    return json.loads((report_dir / "results.json").read_text())


def test_table2_columns_come_from_the_models(results, platform):
    rows = results["table2"]
    assert len(rows) == 5
    s_lin = ek.LinearModel(platform).inverse(paper.TABLE2_POSES)
    s_rig = ek.RigidModel(platform).inverse(paper.TABLE2_POSES)
    s_eq = ek.NonlinearModel(platform).inverse(paper.TABLE2_POSES, check_limits=False)
    s_free = ek.NonlinearModel(platform, ik_mode="free-sliders").inverse(paper.TABLE2_POSES, check_limits=False)
    for k, r in enumerate(rows):
        assert r["pose"] == paper.TABLE2_POSES[k].tolist()
        np.testing.assert_allclose(r["paper_elastokinematic"], paper.TABLE2_ELASTOKINEMATIC[k])
        np.testing.assert_allclose(r["paper_fea"], paper.TABLE2_FEA[k])
        np.testing.assert_allclose(r["linear"], s_lin[k], atol=1e-12)
        np.testing.assert_allclose(r["rigid"], s_rig[k], atol=1e-12)
        np.testing.assert_allclose(r["nonlinear_equilibrium"], s_eq[k], atol=1e-8)
        np.testing.assert_allclose(r["nonlinear_free_sliders"], s_free[k], atol=1e-8)
        assert "calculix_linear" not in r and "calculix_nlgeom" not in r  # --quick runs no FEA


def test_circle_errors_recomputed(results, platform):
    c = results["circle"]
    assert len(c["angle_deg"]) >= 72
    angle = np.radians(c["angle_deg"])
    poses = np.zeros((len(angle), 6))
    poses[:, 0], poses[:, 1] = 6 * np.cos(angle), 6 * np.sin(angle)
    plant = ek.NonlinearModel(platform)
    reached = plant.forward(ek.LinearModel(platform).inverse(poses), check_limits=False)
    err = 1e3 * (reached[:, :2] - poses[:, :2])
    assert c["max_error_um"]["linear"]["x"] == pytest.approx(np.abs(err[:, 0]).max(), abs=1e-6)
    assert c["max_error_um"]["linear"]["y"] == pytest.approx(np.abs(err[:, 1]).max(), abs=1e-6)
    assert set(c["max_error_um"]) == {"linear", "nonlinear"}
    assert c["max_error_um"]["nonlinear"]["x"] < 1e-3  # µm: own IK through own FK


def test_experiment_readings(results, platform):
    exp = results["experiment"]
    assert [(e["axis"], e["commanded"]) for e in exp] == [("x", 1.0), ("x", 6.0), ("y", 1.0), ("y", 6.0)]
    assert [e["paper_measured"] for e in exp] == [0.998437, 6.019799, 1.003296, 6.010391]
    plant = ek.NonlinearModel(platform)
    s = ek.LinearModel(platform).inverse([6.0, 0, 0, 0, 0, 0])
    assert exp[1]["readings_mm"]["linear"] == pytest.approx(plant.forward(s, check_limits=False)[0], abs=1e-9)


def test_stiffness_and_stresses(results, platform):
    np.testing.assert_allclose(results["stiffness"]["platform"], ek.LinearModel(platform).stiffness().platform)
    vm = np.array(results["stresses"]["max_von_mises_MPa"])
    assert vm.shape == (len(results["circle"]["angle_deg"]), 6, 2)
    assert math.isclose(results["stresses"]["peak_MPa"], vm.max())


def test_html_is_complete_and_self_contained(report_dir):
    text = (report_dir / "report.html").read_text()
    for heading in ("1. Table II", "2. Forward check", "3. Circular track", "4. Experiment",
                    "5. Flexure stresses and stiffness", "6. The platform"):
        assert heading in text
    images = re.findall(r'<img alt="([^"]+)" src="data:image/png;base64,', text)
    assert len(images) == 7
    assert len(re.findall(r"<figcaption>", text)) == 7
    assert "http://" not in text and "https://" not in text  # opens offline
    for name in images:
        assert (report_dir / f"{name}.png").stat().st_size > 1000
        assert (report_dir / f"{name}.svg").is_file()
    assert (report_dir / "table2.csv").read_text().startswith("x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg,column,s1_mm")
