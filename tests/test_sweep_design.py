"""elastokin.sweep.design: derived designs stay straight at home; each row checked against its limits."""

import numpy as np
import pyarrow.parquet as pq
import pytest

import elastokin as ek
from elastokin.sweep import apply_design, design, read_parameters


def test_apply_design_keeps_legs_straight_and_moves_home(platform):
    f = apply_design(platform, {"flexure_length": 10.0})
    assert f.home == platform.home and all(leg.rod.length == pytest.approx(80.0, abs=1e-6) for leg in f.legs)
    shorter = apply_design(platform, {"rod_length": 70.0, "base_radius": 85.0})
    # straight legs (Platform checks it) of 13 + 70 + 13 mm, rods trimmed by < 10 µm to one home height
    np.testing.assert_allclose(shorter.leg_lengths, 96.0, atol=0.01)
    np.testing.assert_allclose(np.hypot(*shorter.base_joints[:, :2].T), 85.0, atol=1e-9)
    assert shorter.home[2] < platform.home[2]
    with pytest.raises(ek.ConfigError, match="unknown grid parameter"):
        apply_design(platform, {"elevation": 1.0})


def test_design_rows_meet_their_limits(platform, tmp_path):
    poses = np.array([[3.0, 0, 0, 0, 0, 0], [0, 0, 2.0, 1.0, 0, 0]])
    grid = {"flexure_diameter": [0.8, 1.0], "flexure_length": [13.0, 60.0]}
    r = design(platform, grid, poses, model="linear", cluster=None, output=tmp_path / "d.parquet")
    c = r.columns
    assert r.designs == 4 and list(c["status"]) == ["ok", "ConfigError", "ok", "ConfigError"]
    assert "zero or negative" in c["reason"][1] and np.isnan(c["travel_pos_x_mm"][1])  # kept, not dropped
    for k in (0, 2):
        p = apply_design(platform, {"flexure_diameter": c["flexure_diameter"][k], "flexure_length": 13.0})
        end = ek.check(p, np.array([[c["travel_pos_x_mm"][k], 0, 0, 0, 0, 0]]), model=ek.LinearModel(p))
        # the travel ends on a limit: the stroke (thin flexures) or the allowable stress (1 µm / 0.1 MPa
        # bisection resolution)
        margin = min(end.margins["stroke"][0], end.margins["stress"][0] / 100.0)
        assert abs(margin) < 1e-3
        assert c["linear_error_um"][k] > 0 and np.isfinite(c["linear_error_um"][k])
    assert c["kx_N_per_mm"][2] > c["kx_N_per_mm"][0] and c["stress_margin_MPa"][2] < c["stress_margin_MPa"][0]
    assert pq.read_table(tmp_path / "d.parquet").num_rows == 4
    assert read_parameters(tmp_path / "d.parquet")["grid"]["flexure_length"] == [13.0, 60.0]
