"""FEA writer, reader, mesh and post-processing without running a solver."""

import re
import subprocess
import sys

import numpy as np
import pytest

import elastokin as ek
from elastokin.fea import calculix, mesh as fmesh, results

PLATFORM = ek.load_platform("hou-6pss")


LAZY = """
import sys
import elastokin as ek
assert "elastokin.fea" not in sys.modules
forward = ek.fea.forward
import elastokin.fea
assert forward is elastokin.fea.forward
try:
    ek.no_such_name
except AttributeError as exc:
    print(exc)
"""


def test_fea_is_imported_on_first_use():
    proc = subprocess.run([sys.executable, "-c", LAZY], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "module 'elastokin' has no attribute 'no_such_name'"


@pytest.mark.parametrize(
    "x", [-1.10218211923262e-15, 1 / 3, -123456789.123456789, 1e-300, -1.7976931348623157e308, 0.0]
)
def test_fmt_fits_ccx_field(x):
    s = calculix.fmt(x)
    assert len(s) <= calculix.MAX_FIELD
    assert float(s) == pytest.approx(x, rel=1e-12)  # 13 significant digits


@pytest.mark.parametrize("analysis", ["inverse", "forward"])
def test_deck_numbers_fit_20_chars(analysis):
    m = fmesh.build_mesh(PLATFORM)
    rng = np.random.default_rng(1)
    values = rng.normal(scale=3.0, size=(3, 6)) * np.pi
    deck = calculix.write_deck(PLATFORM, m, analysis, values, nlgeom=True, gravity=True, payload=[0.1] * 6)
    fields = [f.strip() for line in deck.splitlines() if not line.startswith(("*", "**")) for f in line.split(",")]
    numbers = [f for f in fields if re.fullmatch(r"[-+0-9.eE]+", f)]
    assert numbers and max(len(f) for f in numbers) <= 20
    assert deck.count("*STEP") == 3 and deck.count("*END STEP") == 3
    assert "B32R" in deck and "SECTION=PIPE" in deck and "B31" not in deck


def test_deck_linear_has_no_nlgeom():
    m = fmesh.build_mesh(PLATFORM, fmesh.MeshSpec(4, 2.0, 1))
    deck = calculix.write_deck(PLATFORM, m, "inverse", np.zeros((1, 6)), nlgeom=False)
    assert "NLGEOM" not in deck and "*CONTROLS" not in deck


SAMPLE_DAT = """

 displacements (vx,vy,vz) for set NALL and time  0.1000000E+01

         1  1.117935E-03 -1.571153E-15 -2.385245E-18
         2  5.000000E+00  0.000000E+00  1.000000E-07

 forces (fx,fy,fz) for set NSLIDERS and time  0.2000000E+01

         7 -1.000000E-02  3.406344E-14  8.195829E-03
"""


def test_read_dat_sample():
    blocks = calculix.read_dat(SAMPLE_DAT)
    assert [(b.quantity, b.nset, b.time) for b in blocks] == [
        ("displacements", "NALL", 1.0),
        ("forces", "NSLIDERS", 2.0),
    ]
    np.testing.assert_array_equal(blocks[0].nodes, [1, 2])
    assert blocks[0].values.shape == (2, 3) and blocks[0].values[1, 2] == 1e-7
    assert blocks[1].values[0, 0] == -0.01


SAMPLE_FRD = """    1PSTEP                         2           1           1
 -4  STRESS      6    1
 -5  SXX         1    4    1    1
 -1         3 9.99960E-03 1.99992E-02 2.99988E-02 5.99996E-02-1.55063E-01 1.47531E-01
 -1         4 9.99960E-03 1.99992E-02 2.99988E-02 5.99996E-02-1.22537E-01 1.31273E-01
 -3
 -4  DISP        4    1
 -1         3 9.99960E-03 1.99992E-02 2.99988E-02
 -3
"""


def test_read_frd_section_forces_sample():
    tables = calculix.read_frd_section_forces(SAMPLE_FRD)
    assert len(tables) == 1 and sorted(tables[0]) == [3, 4]
    np.testing.assert_allclose(tables[0][3], [9.9996e-3, 1.99992e-2, 2.99988e-2, 5.99996e-2, -0.155063, 0.147531])


def test_solver_errors_quoted():
    out = (
        "iteration 8\n *ERROR: increment size smaller than minimum\n best solution and residuals are in the frd file\n"
    )
    (msg,) = calculix.solver_errors(out)
    assert "increment size smaller than minimum" in msg and "best solution" in msg


def test_graded_points():
    x = fmesh.graded_points(13.0, 32, 16.0)
    h = np.diff(x)
    assert x[0] == 0 and x[-1] == pytest.approx(13.0)
    np.testing.assert_allclose(h, h[::-1], rtol=1e-12)  # symmetric
    assert h[15] / h[0] == pytest.approx(16.0)
    np.testing.assert_allclose(np.diff(fmesh.graded_points(13.0, 4, 1.0)), 3.25)


def test_mesh_from_platform():
    spec = fmesh.MeshSpec()
    m = fmesh.build_mesh(PLATFORM, spec)
    np.testing.assert_allclose(m.nodes[m.upper_joints], PLATFORM.upper_joints_home, atol=1e-9)
    np.testing.assert_allclose(m.nodes[m.sliders], PLATFORM.base_joints, atol=1e-12)
    np.testing.assert_allclose(m.nodes[m.centre], PLATFORM.home_position)
    assert m.flexure_nodes.shape == (6, 2, spec.flexure_elements + 1)
    per_leg = 2 * spec.flexure_elements + spec.rod_elements + 2  # + spoke + stub
    assert m.n_elements == 6 * per_leg
    assert spec.refined().flexure_elements == 2 * spec.flexure_elements
    with pytest.raises(ek.ConfigError):
        fmesh.MeshSpec(flexure_elements=7)


def test_lumped_weights_total():
    m = fmesh.build_mesh(PLATFORM)
    expected = sum(
        np.pi * s.diameter**2 / 4 * s.length * s.material.density * 1e-12 * 9810.0
        for leg in PLATFORM.legs
        for s in leg.segments
    )
    assert m.lumped_weights().sum() == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("nlgeom", [False, True])
def test_fit_pose_recovers_rigid_motion(nlgeom):
    rng = np.random.default_rng(7)
    poses = np.hstack([rng.uniform(-6, 6, (4, 3)), rng.uniform(-5, 5, (4, 3))])
    joints = results.rigid_joint_positions(PLATFORM, poses, nlgeom)
    fitted, residual = results.fit_pose(PLATFORM, joints, nlgeom)
    np.testing.assert_allclose(fitted, poses, atol=1e-9)  # exact data: round-off only
    assert residual.max() < 1e-9


def test_missing_ccx_is_solver_error(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(ek.SolverError, match="ccx.*not found on PATH.*calculix-ccx"):
        ek.fea.inverse(PLATFORM, np.zeros(6), solver="calculix", nlgeom=False)


def test_missing_opensees_is_solver_error(monkeypatch):
    monkeypatch.setattr(ek.fea.opensees, "available", lambda: False)
    with pytest.raises(ek.SolverError, match="openseespy is not importable.*pip install openseespy"):
        ek.fea.inverse(PLATFORM, np.zeros(6), solver="opensees", nlgeom=False)


def test_bad_input_is_config_error():
    with pytest.raises(ek.ConfigError, match=r"shape \(\.\.\., 6\)"):
        ek.fea.inverse(PLATFORM, np.zeros(5))
    with pytest.raises(ek.ConfigError, match="solver must be one of"):
        ek.fea.inverse(PLATFORM, np.zeros(6), solver="ansys")


def test_cli_missing_solver_exit_code(monkeypatch, tmp_path, capsys):
    from elastokin.cli import main

    monkeypatch.setenv("PATH", str(tmp_path))
    assert main(["fea", "ik", "--pose", "1", "0", "0", "0", "0", "0", "--linear"]) == 1
    assert "not found on PATH" in capsys.readouterr().err


def test_jobs_split_batches_in_order_and_at_near_duplicates():
    from elastokin.fea import NEAR_DUPLICATE, _jobs

    flat = np.array([[0.0] * 6, [1.0] * 6, [1.0 + NEAR_DUPLICATE / 10] * 6, [2.0] * 6, [3.0] * 6])
    plain = _jobs(flat, 2, split_near_duplicates=False)
    assert [len(j) for j in plain] == [3, 2]
    split = _jobs(flat, 2, split_near_duplicates=True)
    assert [len(j) for j in split] == [2, 1, 2]  # rows 1 and 2 nearly coincide: row 2 starts anew
    np.testing.assert_array_equal(np.concatenate(split), flat)
    assert len(_jobs(flat[:1], 4, True)) == 1
