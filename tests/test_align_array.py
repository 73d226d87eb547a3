"""Array alignment: two channels at a known pitch, balanced by the rotation about the optical axis.

References: the bench's channel 2 against the closed-form coupling at the offset a rotation about
channel 1 gives it (``pitch · (cos θ − 1, sin θ)``); the routines against the bench's truth
(each channel's optimum at its gap, the true rz between the arrays).
"""

import json

import numpy as np
import pytest

import elastokin as ek
from elastokin.align import (
    GaussianCoupling,
    SimulatedBench,
    balance_channels,
    fibre_frames,
    gradient_search,
    report_json,
    simulate_alignment,
    to_db,
)
from elastokin.cli import main
from elastokin.errors import ConfigError

GAP = 0.025  # mm
PITCH = 0.127  # mm


@pytest.fixture(scope="module")
def platform():
    return ek.load_platform("hou-6pss")


def make_bench(platform, target, *, seed=0, noise=1e-3, channels=2, pitch=PITCH):
    from elastokin.device import Controller, SimulatedPlatform

    axes = SimulatedPlatform(platform, actuator_velocity=5.0, actuator_acceleration=1000.0)
    ctl = Controller(platform, axes, model="nonlinear", frames=fibre_frames(), velocity=5.0, acceleration=500.0)
    return SimulatedBench(
        ctl, GaussianCoupling(), target_pose=target, power_noise=noise, seed=seed, channels=channels, pitch=pitch
    )


def test_channel_2_reads_the_coupling_at_the_offset_the_rotation_gives(platform):
    """Arrays aligned on channel 1 but turned by θ about it: channel 2 sits at p(cos θ − 1, sin θ).
    Noise-free bench, exact pose (nonlinear model of the true platform): to 1e-9 relative."""
    theta = 0.3  # deg
    bench = make_bench(platform, [0, 0, GAP, 0, 0, theta], noise=0.0)
    c = GaussianCoupling()
    t = np.radians(theta)
    offset_um = 1e3 * PITCH * np.array([np.cos(t) - 1.0, np.sin(t)])
    expected = bench.source_power * float(c.efficiency(offset_um, (0.0, 0.0), 1e3 * GAP))
    assert bench.power(1, channel=2) == pytest.approx(expected + bench.dark_power, rel=1e-9)
    assert bench.power(1, channel=1) == pytest.approx(bench.optimum_power(1) + bench.dark_power, rel=1e-9)
    assert bench.rotation_error() == pytest.approx(1e6 * t, rel=1e-9)
    assert bench.alignment_error(2)[0] == pytest.approx(1e3 * np.hypot(*offset_um), rel=1e-6)
    # 0.3° at 127 µm: 0.66 µm; for SMF-28 on a 3 µm mode at zero gap the loss would be
    # 10 log10(e) · 2 d² / (w₁² + w₂²) = 0.129 dB; the 25 µm gap widens the source mode a little
    closed_form = 10 * np.log10(np.e) * 2 * (1e3 * PITCH * np.sin(t)) ** 2 / (5.2**2 + 1.5**2)
    assert float(to_db(expected / bench.optimum_power(2))) == pytest.approx(closed_form, rel=0.2)


def test_balance_brings_both_channels_to_their_optimum(platform):
    """From 0.4° of rz (channel 2 at 0.89 µm, ≈ 0.23 dB down): both channels within 0.01 dB of their
    optimum and the arrays parallel to within 0.01° (0.02 µm at channel 2)."""
    bench = make_bench(platform, [0.001, -0.0008, GAP, 0.1, -0.1, 0.4], seed=3)
    gradient_search(bench)
    before = float(to_db(bench.power(50, channel=2) / bench.optimum_power(2)))
    r = balance_channels(bench)
    assert before > 0.15 and r.found
    for k in (1, 2):
        assert float(to_db(bench.power(50, channel=k) / bench.optimum_power(k))) <= 0.01
    assert abs(bench.rotation_error()) <= np.radians(0.01) * 1e6
    assert abs(r.detail["rz_deg"] - 0.4) <= 0.01  # the command turned by the placement's rz
    assert len(r.detail["channel_powers"]) == 2 and r.moves > 0 and r.elapsed_s > 0


def test_bench_and_routine_reject_bad_channels(platform):
    with pytest.raises(ConfigError, match="channels"):
        make_bench(platform, [0, 0, GAP, 0, 0, 0], channels=0)
    with pytest.raises(ConfigError, match="pitch"):
        make_bench(platform, [0, 0, GAP, 0, 0, 0], pitch=-0.1)
    single = make_bench(platform, [0, 0, GAP, 0, 0, 0], channels=1)
    with pytest.raises(ConfigError, match="channel must be 1"):
        single.power(1, channel=2)
    with pytest.raises(ConfigError, match="second channel"):
        balance_channels(single)


def test_cli_align_two_channels_json(tmp_path, capsys):
    png = tmp_path / "array.png"
    assert (
        main(["align", "--sim", "--seed", "5", "--channels", "2", "--pitch", "127", "--json", "--plot", str(png)]) == 0
    )
    assert png.stat().st_size > 10_000
    out = json.loads(capsys.readouterr().out)
    # the keys unchanged, the array's added
    assert {"first_light", "final", "elapsed_s", "moves", "samples"} <= set(out)
    assert set(out["final"]) == {"power", "loss_db", "loss_db_vs_optimum", "position_error_nm", "angle_error_urad"}
    assert [c["channel"] for c in out["channels"]] == [1, 2]
    assert all(c["loss_db_vs_optimum"] <= 0.01 for c in out["channels"])
    assert set(out["balance"]) == {"rz_deg", "time_s"} and abs(out["rotation_error_urad"]) < 200


@pytest.mark.parametrize("argv", [["--channels", "0"], ["--pitch", "-5"], ["--pitch", "nan"], ["--seed", "-1"]])
def test_cli_align_bad_array_input_is_exit_2(argv, capsys):
    assert main(["align", "--sim", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("elastokin: error:") and err.count("\n") == 1


@pytest.mark.slow
def test_array_recipe_distribution_over_seeds(platform):
    """Random placements (±50 µm, ±20 µm gap, ±0.5° tilt, ±0.5° rz): both channels within 0.01 dB
    of their optimum in every trial; the distribution is printed (-s)."""
    rows = []
    for seed in range(12):
        run = simulate_alignment(platform, seed=seed, channels=2)
        out = report_json(run.report, run.bench)
        rows.append(
            [run.offset[5]]
            + [c["loss_db_vs_optimum"] for c in out["channels"]]
            + [abs(out["rotation_error_urad"]), out["balance"]["time_s"], out["elapsed_s"]]
        )
    rows = np.array(rows)
    print(
        "\narray recipe over 12 seeds: loss vs optimum ch1 max {:.4f} dB, ch2 max {:.4f} dB (median {:.4f}); "
        "|rz error| median {:.0f}, max {:.0f} µrad; balance median {:.2f} s, recipe median {:.2f} s".format(
            rows[:, 1].max(),
            rows[:, 2].max(),
            np.median(rows[:, 2]),
            np.median(rows[:, 3]),
            rows[:, 3].max(),
            np.median(rows[:, 4]),
            np.median(rows[:, 5]),
        )
    )
    assert rows[:, 1].max() <= 0.01 and rows[:, 2].max() <= 0.01
