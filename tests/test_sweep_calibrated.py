"""Calibrated tolerance sweeps (each variant homed and calibrated), rotational errors and their ranking.

In a sweep each variant is simulated by the sweep's own model and calibrated with that model: the
variant is in the fit's family once homed, so the in-sweep tests below are regression tests of
the pipeline (homing, plan, fit, commands), not evidence that a calibrated machine is accurate.
The numbers are judged against OpenSees (a second code) in the ``*_opensees`` tests: the
uncalibrated error of a variant in the default suite (3 solves), the whole homing + calibration
with the FEA as the machine under ``slow``.
"""

import json
from types import SimpleNamespace

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.spatial.transform import Rotation

import elastokin as ek
from elastokin import fea
from elastokin.calibration import Measurements, calibrate, calibration_poses
from elastokin.sweep import CalibrationSettings, Tolerances, tolerance
from elastokin.sweep.calibrated import calibrate_variant, noise_rng, plan
from elastokin.sweep.tolerance import rotation_error
from elastokin.sweep.variants import draw, variant_seeds

POSES = np.array([[0, 0, 0, 0, 0, 0], [4, -2, 1, 0, 0, 0], [0, 3, -2, 1.5, -1, 2]], dtype=float)


def test_calibration_reduces_the_planted_errors_nonlinear(platform, tmp_path):
    # Regression test of the pipeline (the variant is simulated by the model that fits it, so after
    # homing the fit can reach the noise by construction; the FEA version is
    # test_calibrated_variant_on_opensees).  Default tolerances (joints 10 µm, rails 0.02°, rods
    # 10 µm, diameters 0.4 %): ≈ 25 µm RMS before.
    # After homing and a geometry fit from 12 six-DOF poses with 0.1 µm / 1e-4° noise the error is at
    # the noise level (measured 0.15 µm RMS): at least 20× smaller leaves margin for other seeds.
    r = tolerance(
        platform,
        Tolerances(),
        POSES,
        samples=3,
        model="nonlinear",
        seed=1,
        cluster=None,
        calibrated=True,
        output=tmp_path / "c.parquet",
    )
    assert r.failed == 0 and r.failed_calibrated == 0 and set(r.calibration_reason) == {""}
    assert r.error_um["rms"] > 5.0
    assert r.error_um_calibrated["rms"] < r.error_um["rms"] / 20
    assert r.error_urad_calibrated["rms"] < r.error_urad["rms"] / 20
    # the home pose: exactly what the fit alone could not touch (see the next test); homing fixes it
    home_after = 1e3 * np.linalg.norm(r.error_calibrated[:, 0, :3], axis=-1)
    assert home_after.max() < 1.0 < 1e3 * np.linalg.norm(r.error[:, 0, :3], axis=-1).min()
    # the fit reached the noise: RMS residual of 0.1 µm-per-component noise ≈ 0.1 µm (a stalled fit: µm)
    assert np.all(r.calibration_residual_um < 0.3)
    # the errors before calibration are those of the uncalibrated sweep, bit for bit
    plain = tolerance(platform, Tolerances(), POSES, samples=3, model="nonlinear", seed=1, cluster=None)
    np.testing.assert_array_equal(plain.error, r.error)
    table = pq.read_table(tmp_path / "c.parquet")
    assert {"error_um_calibrated", "error_urad_calibrated", "status_calibrated", "dx_mm_calibrated"} <= set(
        table.column_names
    )
    np.testing.assert_array_equal(table["error_um_calibrated"].to_numpy(), home_and_rest(r))
    doc = r.to_json()
    assert doc["calibrated"] and doc["error_um_calibrated"] == r.error_um_calibrated
    assert doc["calibration"]["poses"] == 12
    assert doc["sensitivity_calibrated"] == []  # 3 variants cannot be ranked on 66 coordinates


def home_and_rest(r):
    return 1e3 * np.linalg.norm(r.error_calibrated[..., :3], axis=-1).ravel()


def test_without_homing_the_fit_cannot_touch_the_home_error(platform):
    # The diagnosis of the first wiring: a rod length error makes the as-built leg straight at a slider
    # reading -t, but every platform the fit can describe is straight with P at home at reading 0.  Fit
    # the variant's measurements directly (no homing): the home pose misses by the same amount after.
    v, offset, _ = draw(platform, Tolerances(), variant_seeds(1, 1)[0])
    truth = ek.LinearModel(v)
    plan = calibration_poses(platform, 12, model="linear")
    data = Measurements(plan.actuators, truth.forward(plan.actuators + offset))
    cal = calibrate(platform, data, model="linear", max_iterations=5)
    home_before = truth.forward(offset)
    home_after = truth.forward(ek.LinearModel(cal.platform).inverse(np.zeros(6)) + offset)
    assert 1e3 * np.linalg.norm(home_before[:3]) > 5.0
    # linear model: reading 0 is home for any parameters, so the miss is identical to round-off (1e-12 mm)
    np.testing.assert_allclose(home_after, home_before, atol=1e-12)


def test_calibrated_numbers_do_not_depend_on_chunking(platform):
    kw = dict(samples=2, model="linear", seed=5, cluster=None, calibrated=True)
    a = tolerance(platform, Tolerances(), POSES, chunk_size=1, **kw)
    b = tolerance(platform, Tolerances(), POSES, chunk_size=2, **kw)
    np.testing.assert_array_equal(a.error_calibrated, b.error_calibrated)
    np.testing.assert_array_equal(a.calibration_residual_um, b.calibration_residual_um)
    assert a.error_um_calibrated["rms"] < a.error_um["rms"] / 20


def test_calibration_settings_are_checked():
    for bad in ({"poses": 0}, {"parameters": "everything"}, {"noise_mm": -1.0}, {"within": (5.0,)}):
        with pytest.raises(ek.ConfigError, match="calibration"):
            CalibrationSettings(**bad)


def test_rotation_error_is_the_rotation_vector_of_the_miss():
    # invariant: reached = exp(w) · commanded (base frame) → rotation_error returns w (1e-12 rad round-off)
    rng = np.random.default_rng(3)
    poses = np.hstack([rng.uniform(-5, 5, (4, 3)), rng.uniform(-3, 3, (4, 3))])
    w = rng.normal(0.0, 1e-4, (4, 3))
    reached = (Rotation.from_rotvec(w) * Rotation.from_euler("xyz", poses[:, 3:], degrees=True)).as_euler(
        "xyz", degrees=True
    )
    error = np.zeros((1, 4, 6))
    error[0, :, 3:] = reached - poses[:, 3:]
    error[0, 2] = np.nan  # a failed row stays NaN
    out = rotation_error(poses, error)[0]
    np.testing.assert_allclose(out[[0, 1, 3]], w[[0, 1, 3]], atol=1e-12)
    assert np.isnan(out[2]).all()


def test_rotational_sensitivity_ranks_a_planted_rail_first(platform):
    # leg 3's rail σ ten times the others: it dominates the rotational error as well as the translational
    rail = [0.02] * 6
    rail[2] = 0.2
    tol = Tolerances(joint=0.0, rail=tuple(rail), length=0.002, diameter=0.0)
    r = tolerance(platform, tol, POSES[1:], samples=40, model="linear", seed=1, cluster=None, chunk_size=20)
    assert r.sensitivity_rotation[0]["parameter"] == "rail[3]"
    assert r.sensitivity_rotation[0]["share"] > 0.5 > r.sensitivity_rotation[1]["share"]
    assert sum(d["share"] for d in r.sensitivity_rotation) <= 1.0 + 1e-12
    assert r.error_urad["rms"] > 0 and "error_urad" in r.to_json()


def test_cli_calibrated_json(tmp_path, capsys):
    from elastokin.cli import main

    out = tmp_path / "s.parquet"
    args = ["sweep", "tolerance", "--samples", "2", "--cluster", "none", "--model", "linear", "--seed", "3"]
    assert main([*args, "--calibrated", "--output", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"error_um", "error_urad", "sensitivity", "sensitivity_rotation", "error_um_calibrated"} <= set(doc)
    assert doc["calibrated"] is True and doc["error_um_calibrated"]["rms"] < doc["error_um"]["rms"]
    assert main([*args, "--calibrated", "--calibration-poses", "0"]) == 2
    assert "poses" in capsys.readouterr().err


@pytest.mark.slow  # a local cluster starts (≈ 20 s on the shared machine)
def test_calibrated_numbers_on_a_local_cluster(platform):
    # Dask's nanny pins OpenBLAS/OpenMP/MKL to one thread in each worker; this process may use two, and
    # the fit's SVDs then add in another order: measured 1.6e-11 mm apart (bit-identical with
    # OPENBLAS_NUM_THREADS=1 here, as `make bench` sets it); the bound is 1e-9 mm.
    kw = dict(samples=2, model="linear", seed=2, chunk_size=1, calibrated=True)
    a = tolerance(platform, Tolerances(), POSES, cluster=None, **kw)
    b = tolerance(platform, Tolerances(), POSES, cluster="local", workers=2, **kw)
    assert b.engine == "dask.distributed"
    np.testing.assert_array_equal(a.error, b.error)
    np.testing.assert_allclose(b.error_calibrated[..., :3], a.error_calibrated[..., :3], rtol=0, atol=1e-9)


def _need_opensees():
    if not fea.opensees.available():
        pytest.skip("OpenSeesPy is not installed (the [fea] extra)")


@pytest.mark.fea
def test_sweep_error_of_a_variant_is_what_opensees_says(platform):
    """The sweep's (uncalibrated) error of one variant against OpenSees corotational beams of the
    variant at the same readings (slider offset included).  Measured 0.023 µm / 0.95 µrad apart
    (the errors themselves 18-22 µm); bounds 0.1 µm (4×, below the rod model's ≤ 0.22 µm from
    OpenSees over ±6 mm on the default mesh, README) and 3 µrad (3×)."""
    _need_opensees()
    r = tolerance(platform, Tolerances(), POSES, samples=1, model="nonlinear", seed=1, cluster=None)
    variant, offset, _ = draw(platform, Tolerances(), variant_seeds(1, 1)[0])
    s = ek.NonlinearModel(platform).inverse(POSES)
    reached = fea.forward(variant, s + offset, solver="opensees", stresses=False).poses
    truth = reached - POSES
    assert 1e3 * np.linalg.norm(truth[:, :3], axis=1).min() > 5.0  # µm: the variant misses every pose
    assert 1e3 * np.abs(r.error[0, :, :3] - truth[:, :3]).max() < 0.1  # µm
    assert 1e6 * np.radians(np.abs(r.error[0, :, 3:] - truth[:, 3:])).max() < 3.0  # µrad


class _FEAVariant:
    """The sweep's ``machine(readings) -> FKResult``-like, played by OpenSees (default mesh)."""

    def __init__(self, variant, offset):
        self.variant, self.offset = variant, offset

    def __call__(self, readings):
        readings = np.atleast_2d(readings)
        poses = fea.forward(self.variant, readings + self.offset, solver="opensees", stresses=False).poses
        n = len(readings)
        return SimpleNamespace(poses=np.asarray(poses), status=np.full(n, "ok", object), reason=np.full(n, "", object))


@pytest.mark.fea
@pytest.mark.slow  # ≈ 20 OpenSees solves: homing, 12 measurements, 3 commanded poses
def test_calibrated_variant_on_opensees(platform):
    """Homing and calibration of one sweep variant with OpenSees as the machine: the calibrated rod
    model commands a machine it does not model exactly.  Measured: 18-22 µm before, 0.08-0.14 µm
    after (in-sweep, the rod model as the machine: 0.08-0.14 µm too), home 0.08 µm.  Bound 0.5 µm:
    the 0.1 µm instrument noise through 12 poses and the rod-vs-OpenSees difference (0.02 µm
    here), ≈ 4× the measured; and ≥ 10× better than before."""
    _need_opensees()
    settings = CalibrationSettings()
    seed = variant_seeds(1, 1)[0]
    variant, offset, _ = draw(platform, Tolerances(), seed)
    machine = _FEAVariant(variant, offset)
    out = calibrate_variant(
        platform, machine, plan(platform, settings, "nonlinear"), POSES, "nonlinear", {}, settings, noise_rng(seed)
    )
    assert out["reason"] == "" and (out["status"] == "ok").all()
    before = 1e3 * np.linalg.norm(
        machine(ek.NonlinearModel(platform).inverse(POSES)).poses[:, :3] - POSES[:, :3], axis=1
    )
    after = 1e3 * np.linalg.norm(out["poses"][:, :3] - POSES[:, :3], axis=1)
    assert out["home_um"] < 1.0  # µm: homed to the instrument (0.1 µm noise)
    assert after.max() < 0.5 and after.max() * 10 < before.max()
