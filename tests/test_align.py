"""Alignment routines on the simulated bench: the device layer's machine, the true pose, noise.

The reference for "aligned" is the coupling model's own optimum at the true pose
(:meth:`SimulatedBench.alignment_error`, from the closed-form :meth:`GaussianCoupling.best_offset`,
itself tested against a numerical maximisation in test_align_coupling.py).  Simulated times are
deterministic (the simulated clock), so the issue's time targets are asserted on them.
"""

import json

import numpy as np
import pytest

import elastokin as ek
from elastokin.align import (
    GaussianCoupling,
    SimulatedBench,
    area_scan,
    fibre_frames,
    gradient_search,
    pivot_drift,
    random_placement,
    report_json,
    simulate_alignment,
    spiral_search,
    to_db,
)
from elastokin.cli import main
from elastokin.errors import LimitError

GAP = 0.025  # mm


@pytest.fixture(scope="module")
def platform():
    return ek.load_platform("hou-6pss")


def make_bench(platform, target, *, model="nonlinear", seed=0, noise=1e-3):
    from elastokin.device import Controller, SimulatedPlatform

    axes = SimulatedPlatform(platform, actuator_velocity=5.0, actuator_acceleration=1000.0)
    ctl = Controller(platform, axes, model=model, frames=fibre_frames(), velocity=5.0, acceleration=500.0)
    return SimulatedBench(ctl, GaussianCoupling(), target_pose=target, power_noise=noise, seed=seed)


def test_spiral_finds_first_light_and_stops_there(platform):
    bench = make_bench(platform, [0.030, -0.020, GAP, 0.2, -0.1, 0])
    r = spiral_search(bench, threshold=1e-6)
    assert r.found and r.final_power >= 1e-6
    # it stopped within one turn (8 µm of radius) of the first reading over threshold
    radius = np.hypot(*r.path[:-1, :2].T)
    first = np.flatnonzero(r.powers[:-1] >= 1e-6)[0]
    assert radius[-1] - radius[first] <= 0.008 + 1e-3
    assert r.moves >= 1 and r.samples == len(r.powers) and r.elapsed_s > 0


@pytest.mark.parametrize("estimator, tol_nm", [("gaussian", 50.0), ("centroid", 1500.0)])
def test_area_scan_estimates_the_peak(platform, estimator, tol_nm):
    """Gaussian fit: exact model of the coupling, so within noise (≪ 50 nm); centroid: biased by
    the 20 % cut of a 30 µm window, ≤ 1.5 µm (still well inside the gradient search's reach)."""
    bench = make_bench(platform, [0.006, 0.004, GAP, 0, 0, 0])
    r = area_scan(bench, estimator=estimator)
    lateral_nm, _ = bench.alignment_error()
    assert r.found and lateral_nm < tol_nm


def test_gradient_search_converges_to_the_true_optimum(platform):
    """0.1 % power noise: the Newton step's noise is ~1 nm; 20 nm is the issue's target."""
    bench = make_bench(platform, [0.0015, -0.0012, GAP, 0.3, 0.2, 0])
    r = gradient_search(bench)
    lateral_nm, _ = bench.alignment_error()
    assert r.found and lateral_nm < 20.0
    assert float(to_db(bench.power(50) / bench.optimum_power())) < 0.01


def test_full_recipe_meets_the_targets(platform):
    run = simulate_alignment(platform, seed=4)
    out = report_json(run.report, run.bench)
    assert out["first_light"]["found"]
    assert out["final"]["position_error_nm"] <= 20.0
    assert out["final"]["loss_db_vs_optimum"] <= 0.01
    assert out["elapsed_s"] <= 5.0  # simulated seconds
    assert set(run.report.stages) == {"first_light", "area_scan", "gradient", "angular", "final"}


def test_pivot_holds_with_the_nonlinear_model_only(platform):
    """The controller's pivot is the fibre tip: its true excursion over ±1° of tilt.

    The nonlinear model is the truth here (a perfect calibration), so only encoder
    quantisation (1 nm) and solver tolerance remain; the linear and rigid models of the same
    platform miss by µm (measured: linear 6.5 µm, rigid 2.2 µm), far beyond the 0.7 µm
    1-dB width of a 3 µm mode."""
    drift = {
        m: pivot_drift(make_bench(platform, [0, 0, GAP, 0, 0, 0], model=m), span=1.0, points=5)
        for m in ("nonlinear", "linear", "rigid")
    }
    assert drift["nonlinear"] <= 0.5
    assert drift["linear"] > 2.0 and drift["rigid"] > 1.0


def test_a_scan_beyond_the_stroke_moves_nothing(platform):
    bench = make_bench(platform, [0, 0, GAP, 0, 0, 0])
    before = bench.axes.true_actuators()
    far = np.zeros((3, 6))
    far[:, 0] = [0.0, 10.0, 20.0]  # 20 mm along x: beyond the sliders' stroke
    with pytest.raises(LimitError):
        bench.scan(far, rate=1000.0)
    np.testing.assert_array_equal(bench.axes.true_actuators(), before)


def test_the_fibre_may_not_touch_the_facet(platform):
    bench = make_bench(platform, [0, 0, 0.005, 0, 0, 0])
    with pytest.raises(LimitError, match="touch"):
        bench.move_to([0, 0, 0.010, 0, 0, 0])
        bench.power()


def test_cli_align_json_and_plot(tmp_path, capsys):
    png = tmp_path / "scan.png"
    assert main(["align", "--sim", "--seed", "2", "--json", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"first_light", "final", "elapsed_s", "moves", "samples"}
    assert set(out["first_light"]) == {"found", "time_s", "power"}
    assert set(out["final"]) == {"power", "loss_db", "loss_db_vs_optimum", "position_error_nm", "angle_error_urad"}
    assert out["final"]["position_error_nm"] <= 20.0
    assert png.stat().st_size > 10_000


def test_cli_align_no_light_is_exit_3(capsys):
    assert main(["align", "--sim", "--offset", "0.3", "0", "0", "0", "0", "0", "--json"]) == 3
    assert "no first light" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv",
    [
        ["align"],
        ["align", "--sim", "--noise", "-1"],
        ["align", "--sim", "--offset", "0", "0", "-0.03", "0", "0", "0"],
        ["align", "--sim", "--mfd", "0", "3"],
    ],
)
def test_cli_align_bad_input_is_exit_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("elastokin: error:") and err.count("\n") == 1


@pytest.mark.slow
def test_first_light_in_200_seeded_trials(platform):
    """Issue target: 100 % of 200 placements within ±50 µm / ±20 µm / ±0.5°, median ≤ 2 s."""
    times = []
    for seed in range(200):
        offset = random_placement(seed)
        bench = make_bench(platform, offset + [0, 0, GAP, 0, 0, 0], seed=seed)
        r = spiral_search(bench, threshold=1e-6)
        assert r.found, f"seed {seed}: no first light"
        times.append(r.elapsed_s)
    assert np.median(times) <= 2.0


@pytest.mark.slow
def test_recipe_distribution_over_30_trials(platform):
    errors, losses, times = [], [], []
    for seed in range(30):
        run = simulate_alignment(platform, seed=seed)
        out = report_json(run.report, run.bench)
        errors.append(out["final"]["position_error_nm"])
        losses.append(out["final"]["loss_db_vs_optimum"])
        times.append(out["elapsed_s"])
    assert max(errors) <= 20.0 and max(losses) <= 0.01 and np.median(times) <= 5.0


@pytest.mark.slow
def test_pivot_holds_on_a_calibrated_platform(platform):
    """The issue's pivot target on a *calibrated* platform: the machine is as built (joints ±20 µm,
    rails ±0.5 mrad, flexures ±0.4 %, seed 14), the controller believes the platform ek.calibrate
    identified from 40 pose-sensor readings of it (0.05 µm, 1 µrad).  Reference: the simulated truth
    (the as-built platform's equilibrium at the true slider positions).  Measured (±1°, 5 stops per
    axis; rerun 2026-12-22, rails tilted in ``frame_along``'s basis): calibrated nonlinear
    0.006 µm, linear 6.5 µm, rigid 2.2 µm; the nominal nonlinear controller on the same machine
    0.26 µm (0.31 µm before the rail-basis change)."""
    from elastokin.device import Controller, SimulatedPlatform

    from .test_align_asbuilt import as_built_machine, calibrated_machine

    as_built = as_built_machine()  # seed 14, the default bounds (shared with test_align_asbuilt.py)

    def drift(believed, model):
        axes = SimulatedPlatform(as_built, actuator_velocity=5.0, actuator_acceleration=1000.0)
        ctl = Controller(believed, axes, model=model, frames=fibre_frames(), velocity=5.0, acceleration=500.0)
        bench = SimulatedBench(ctl, GaussianCoupling(), target_pose=[0, 0, GAP, 0, 0, 0], seed=0)
        return pivot_drift(bench, span=1.0, points=5)

    calibrated = {m: drift(calibrated_machine(), m) for m in ("nonlinear", "linear", "rigid")}
    nominal = drift(platform, "nonlinear")
    print(f"\npivot drift over ±1°, calibrated platform: {calibrated} µm; nominal nonlinear {nominal:.3f} µm")
    assert calibrated["nonlinear"] <= 0.5  # the target
    # the calibration is what holds it: at least 10× below the uncalibrated controller's drift
    assert calibrated["nonlinear"] * 10 <= nominal
    assert calibrated["linear"] > 2.0 and calibrated["rigid"] > 1.0  # many times the 0.7 µm 1-dB width
