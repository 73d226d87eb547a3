"""``--shear`` / ``model_options={"shear": True}`` on the sweeps and the alignment bench (issue 19).

Each check recomputes a number of the command by hand with ``NonlinearModel(shear=True)`` (a
second path through the same model: the wiring is what is tested; the shear model itself is
checked against Exudyn, OpenSees and closed forms in tests/test_shear*.py), and shows that the
shear-free answer differs by more than the tolerance, so the option cannot have been dropped.
"""

import json

import numpy as np
import pytest

import elastokin as ek
from elastokin.cli import main
from elastokin.cli.sweep import DEFAULT_POSES
from elastokin.sweep import Tolerances, apply_design, design, read_parameters, tolerance
from elastokin.sweep.variants import draw, variant_seeds

POSES = np.array([[0, 0, 0, 0, 0, 0], [4, -2, 1, 0, 0, 0], [0, 3, -2, 1.5, -1, 2]], dtype=float)
SHEAR = {"shear": True}


def test_tolerance_sweep_drives_sheared_variants_with_sheared_inputs(platform, tmp_path):
    out = tmp_path / "t.parquet"
    r = tolerance(platform, Tolerances(), POSES, samples=2, seed=4, cluster=None, model_options=SHEAR, output=out)
    assert r.failed == 0 and read_parameters(out)["model_options"] == SHEAR
    s = ek.NonlinearModel(platform, shear=True).inverse(POSES)
    for k, seed in enumerate(variant_seeds(4, 2)):
        variant, offset, _ = draw(platform, Tolerances(), seed)
        by_hand = ek.NonlinearModel(variant, shear=True).forward(s + offset) - POSES
        np.testing.assert_allclose(r.error[k], by_hand, atol=1e-9)  # mm, deg: both solves converge to 1e-10
    plain = tolerance(platform, Tolerances(), POSES, samples=2, seed=4, cluster=None)
    # shear in both the inverse and the variants' forward: the errors differ by up to 2.5e-6 mm and
    # 6.7e-6° (measured), 1000x the tolerance above
    assert np.abs(plain.error - r.error).max() > 1e-6


def test_calibrated_sweep_with_shear(platform):
    # calibrated=True with model_options (refused before): the shear model homes, fits and commands
    # the sheared variant; after calibration the error is at the 0.1 µm noise (as in
    # test_sweep_calibrated.py for the shear-free model: ≥ 20× smaller than before)
    r = tolerance(platform, Tolerances(), POSES, samples=1, seed=1, cluster=None, calibrated=True, model_options=SHEAR)
    assert r.failed_calibrated == 0 and set(r.calibration_reason) == {""}
    assert r.error_um_calibrated["rms"] < r.error_um["rms"] / 20
    assert np.all(r.calibration_residual_um < 0.3)


def test_design_sweep_with_shear(platform):
    grid = {"flexure_diameter": [1.0, 1.3]}
    r = design(platform, grid, POSES, model_options=SHEAR, cluster=None)
    plain = design(platform, grid, POSES, cluster=None)
    assert (r.columns["status"] == "ok").all()
    for k, d in enumerate(grid["flexure_diameter"]):
        p = apply_design(platform, {"flexure_diameter": d})
        miss = ek.NonlinearModel(p, shear=True).forward(ek.LinearModel(p).inverse(POSES))[:, :3] - POSES[:, :3]
        assert r.columns["linear_error_um"][k] == pytest.approx(1e3 * np.linalg.norm(miss, axis=1).max(), abs=1e-6)
        stress = ek.check(p, POSES, model=ek.NonlinearModel(p, shear=True)).stress
        assert r.columns["max_stress_MPa"][k] == pytest.approx(np.nanmax(stress), rel=1e-12)
    # shear-free: the linear model's error differs by 0.02 µm at d = 1 mm (more at 1.3 mm)
    assert np.abs(r.columns["linear_error_um"] - plain.columns["linear_error_um"]).min() > 1e-3
    with pytest.raises(ek.ConfigError, match="model 'linear' has no option 'shear'"):
        design(platform, grid, POSES, model="linear", model_options=SHEAR, cluster=None)


def test_cli_sweep_shear(platform, tmp_path, capsys):
    out = tmp_path / "t.parquet"
    args = ["sweep", "tolerance", "--samples", "1", "--seed", "2", "--cluster", "none"]
    assert main([*args, "--shear", "--output", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert read_parameters(out)["model_options"] == SHEAR
    api = tolerance(platform, Tolerances(), DEFAULT_POSES, samples=1, seed=2, cluster=None, model_options=SHEAR)
    assert doc["error_um"]["max"] == pytest.approx(api.error_um["max"], rel=1e-12)
    assert main([*args, "--shear"]) == 0
    assert "model nonlinear (shear)" in capsys.readouterr().out
    grid = ["--grid", "flexure_diameter", "1", "1", "1", "--cluster", "none", "--output", str(tmp_path / "d.parquet")]
    assert main(["sweep", "design", *grid, "--shear", "--json"]) == 0
    capsys.readouterr()
    assert read_parameters(tmp_path / "d.parquet")["model_options"] == SHEAR
    for kind, model in (("tolerance", "linear"), ("tolerance", "rigid")):
        assert main([*args[:1], kind, *args[2:], "--model", model, "--shear"]) == 2
        assert f"--shear does not apply to --model {model}" in capsys.readouterr().err
    assert main(["sweep", "design", *grid, "--model", "linear", "--shear"]) == 2
    assert "--shear does not apply to --model linear" in capsys.readouterr().err


def _machine_follows(axes, shear, pose=(0.0, 0.0, 0.0, 3.0, 3.0, 3.0)):
    """Drive a SimulatedPlatform to the sliders of ``pose`` and compare its true pose with the
    nonlinear forward of its platform (shear-deformable or not): the largest difference, mm and deg."""
    s = ek.NonlinearModel(axes.as_built, shear=True).inverse(np.asarray(pose))
    axes.move_to(s)
    while not axes.on_target().all():
        axes.sleep(0.05)  # simulated clock: instant; the server's wall clock: real time (< 1 s)
    reached = axes.true_actuators()
    return np.abs(axes.true_pose() - ek.NonlinearModel(axes.as_built, shear=shear).forward(reached)).max()


def test_simulated_bench_with_shear(platform):
    from elastokin.align.simulation import simulated_bench

    bench = simulated_bench(platform, seed=2, shear=True)
    assert bench.device.model.shear is True
    # the machine is the sheared rod: 1e-9 (both forward solves converge to 1e-10), shear-free 5e-5 away
    assert _machine_follows(bench.axes, shear=True) < 1e-9
    bench = simulated_bench(platform, seed=2, shear=True)
    assert _machine_follows(bench.axes, shear=False) > 1e-5
    linear = simulated_bench(platform, seed=2, model="linear", shear=True)  # the API may mix: a linear controller
    assert linear.device.model.name == "linear" and _machine_follows(linear.axes, shear=True) < 1e-9
    assert simulated_bench(platform, seed=2).device.model.shear is False
    with pytest.raises(ek.ConfigError, match="shear must be True or False"):
        simulated_bench(platform, shear="yes")


def test_cli_align_shear(platform, capsys):
    from elastokin.align import report_json, simulate_alignment

    assert main(["align", "--sim", "--seed", "2", "--shear", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    # the CLI's run is the API's with shear=True, number for number (simulated clock, seeded noise);
    # shear-free, the final lateral error differs (0.671 vs 0.734 nm, measured)
    for shear in (True, False):
        run = simulate_alignment(platform, seed=2, shear=shear)
        error = report_json(run.report, run.bench)["final"]["position_error_nm"]
        assert (doc["final"]["position_error_nm"] == pytest.approx(error, rel=1e-9)) is shear
    assert doc["final"]["position_error_nm"] <= 20.0  # the recipe's target, as without shear
    for model in ("linear", "rigid"):
        assert main(["align", "--sim", "--model", model, "--shear"]) == 2
        assert f"--shear does not apply to --model {model}" in capsys.readouterr().err


@pytest.mark.parametrize("align", [False, True])
def test_serve_shear_builds_sheared_machine_and_controller(align):
    from elastokin.cli import build_parser
    from elastokin.cli.serve import build_server

    argv = ["serve", "--shear", "--port", "0"] + (["--align"] if align else [])
    server = build_server(build_parser().parse_args(argv))
    with server:
        controller = server.device.bench.device if align else server.device.controller
        assert controller.model.shear is True
        assert _machine_follows(controller.axes, shear=True) < 1e-9
