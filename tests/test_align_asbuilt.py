"""The alignment recipe on an as-built machine: the drawing's controller and a calibrated one.

The simulated machine is a seeded as-built platform (:func:`elastokin.manufacturing.as_built_platform`:
joints ±20 µm, rails ±0.5 mrad, flexure diameters ±0.4 %, seed 14 — the machine of the slow pivot
test in test_align.py); the power meter reads the coupling at its **true** pose (its equilibrium at
the true slider positions).  Two controllers drive it:

(a) the **nominal** controller, which believes the drawing (``hou-6pss``);
(b) a **calibrated** controller, which believes what :func:`ek.calibrate` identified from 40
    D-optimal pose-sensor readings of the machine (0.05 µm, 1 µrad;
    :func:`elastokin.align.calibrated_platform`, geometry + flexure diameters).

References: the truth of the simulated bench — the lateral distance from the coupling optimum at
the true relative pose (:meth:`SimulatedBench.alignment_error`, through
:meth:`GaussianCoupling.best_offset`, tested against a numerical maximisation of the overlap
integral in test_align_coupling.py), the loss against the optimum power at the true gap, and the
true position of the fibre tip (the as-built platform's pose through the tool transform), against
which the controller's own record of where it aligned is compared.

What they show (measured, placement seed 4): both meet the recipe's targets (≤ 20 nm, ≤ 0.01 dB) —
the recipe is closed-loop on power, and over its ±15 µm scans the drawing's kinematic error is a few
nm — but only the calibrated controller knows where the aligned fibre is: its read-back is 2.0 nm
from the true tip, the nominal controller's 218 nm (the placement asks 0.42° of tilt, and the
drawing's pivot is off by 156 nm at 0.5°).  Over 10 placements (slow test): read-back error
nominal 32–218 nm, calibrated 1.2–4.0 nm.
"""

import functools

import numpy as np
import pytest

import elastokin as ek
from elastokin.align import align, calibrated_platform, report_json, simulated_bench
from elastokin.align.gcs import AlignmentGCSDevice
from elastokin.device.gcs import GCSSession
from elastokin.manufacturing import as_built_platform

#: The as-built machine: its seed and error bounds (mm, rad, relative), spelt out so that a change of
#: the generator's defaults does not change the machine these numbers were measured on.
MACHINE = dict(seed=14, joint=0.020, rail=0.5e-3, diameter=0.004)
#: The recipe's targets (docs/align.md): lateral error from the coupling optimum, nm; loss from the
#: optimum at the gap, dB; simulated time, s.
TARGET_NM, TARGET_DB, TARGET_S = 20.0, 0.01, 5.0
#: The calibrated controller's record of the aligned tip vs the true tip, nm: its pivot holds 6 nm
#: over ±1° (test_align.py, slow), the encoders read to 1 nm; measured 1.2–4.0 nm over 10 placements.
READ_BACK_NM = 10.0


@functools.cache
def as_built_machine():
    """The seeded as-built platform of :data:`MACHINE` (one per process: tests share it)."""
    return as_built_platform(ek.load_platform("hou-6pss"), **MACHINE)


@functools.cache
def calibrated_machine():
    """:func:`calibrated_platform` of the drawing from 40 simulated pose-sensor readings of
    :func:`as_built_machine` (≈ 12 s of CPU, once per process)."""
    result = calibrated_platform(ek.load_platform("hou-6pss"), as_built_machine(), count=40)
    assert result.converged, result.message
    return result.platform


@pytest.fixture(scope="module")
def platform():
    return ek.load_platform("hou-6pss")


@pytest.fixture(scope="module")
def calibrated():
    """The calibrated platform (its ≈ 12 s of calibration shows as this fixture's setup)."""
    return calibrated_machine()


def run_recipe(believed, seed):
    """The recipe (:func:`align`) on the as-built machine driven by a controller believing ``believed``.

    Returns
    -------
    out : dict
        :func:`report_json`'s object (the truth: nm, dB, s).
    read_back_nm : float
        Distance between the tip position the controller reads back at the end (encoders through
        its forward kinematics) and the true tip position, nm.  The fibre frame's work frame is the
        tip at home with the home frame's axes (:func:`fibre_frames`), so the true command-frame
        position is the true tip's displacement since the start.
    bench : SimulatedBench
    """
    bench = simulated_bench(believed, as_built=as_built_machine(), seed=seed)
    tip_at_start = bench.fibre_tip().copy()  # the sliders are at home: nothing has moved yet
    report = align(bench)
    true_xyz = bench.fibre_tip() - tip_at_start
    read_back = bench.device.position()[:3]  # what the controller believes (encoders → its FK)
    return report_json(report, bench), 1e6 * float(np.linalg.norm(read_back - true_xyz)), bench


def test_the_as_built_machine_is_not_the_drawing(platform, calibrated):
    """The machine the other tests align on differs from the drawing by more than the targets resolve:
    the same slider inputs (the drawing's IK of a 0.5° tilt about the fibre tip) put the as-built
    platform's fibre tip more than 50 nm (2.5× the 20 nm target) from where the drawing says
    (reference: the as-built platform's forward kinematics; measured 156 nm; 313 nm at 1°), while the
    calibrated platform predicts it within :data:`READ_BACK_NM` (measured 2.7 nm)."""
    from elastokin.motion import Transform

    tool = Transform.from_pose([0, 0, 10.0, 0, 0, 0])

    def tip(p, s):
        q = ek.NonlinearModel(p).forward(s)
        return (Transform.from_pose(q) @ tool).translation

    s = ek.NonlinearModel(platform).inverse(
        (Transform.from_pose([0, 0, 10.0, 0.5, 0, 0]) @ tool.inv()).as_pose()
    )  # 0.5° about rx, pivot at the tip
    truth = tip(as_built_machine(), s)
    assert 1e6 * np.linalg.norm(tip(platform, s) - truth) > 50.0  # nm
    assert 1e6 * np.linalg.norm(tip(calibrated, s) - truth) < READ_BACK_NM  # nm


def test_recipe_with_the_calibrated_controller_meets_the_targets(calibrated):
    """(b): the recipe's nm, dB and time targets hold on the as-built machine for the controller
    calibrated from 40 measurements of it, and its record of the aligned position is the truth to
    :data:`READ_BACK_NM`.  Measured (seed 4): 1.9 nm, 0.00003 dB, 2.63 s simulated, residual tilt
    1.0 mrad, read-back 2.0 nm from the true tip."""
    out, read_back_nm, _ = run_recipe(calibrated, seed=4)
    print(f"\ncalibrated controller: {out['final']}, {out['elapsed_s']:.2f} s, read-back {read_back_nm:.1f} nm")
    assert out["first_light"]["found"]
    assert out["final"]["position_error_nm"] <= TARGET_NM
    assert out["final"]["loss_db_vs_optimum"] <= TARGET_DB
    assert out["elapsed_s"] <= TARGET_S
    assert read_back_nm <= READ_BACK_NM


def test_recipe_with_the_nominal_controller_aligns_but_misplaces_the_fibre(platform):
    """(a): the drawing's controller on the same machine.  The recipe closes its loops on power, so
    it still reaches the targets (measured, seed 4: 2.6 nm, 0.0015 dB, 2.59 s; residual tilt
    4.6 mrad; 10 placements: ≤ 2.6 nm, ≤ 0.0038 dB, all within the targets) — but the controller's
    record of the aligned position is 218 nm from the true tip (the drawing's kinematics 45 µm off
    home at 0.42° of tilt; 0.3 of the 0.7 µm 1-dB width of a 3 µm mode), more than 10× the
    calibrated controller's bound (asserted: the calibration is what makes the controller's record
    of an optimum worth keeping, e.g. to return to it)."""
    out, read_back_nm, _ = run_recipe(platform, seed=4)
    print(f"\nnominal controller: {out['final']}, {out['elapsed_s']:.2f} s, read-back {read_back_nm:.1f} nm")
    assert out["first_light"]["found"]
    assert out["final"]["position_error_nm"] <= TARGET_NM
    assert out["final"]["loss_db_vs_optimum"] <= TARGET_DB
    assert read_back_nm > 10 * READ_BACK_NM  # 100 nm: the pivot error at 0.42° of tilt


def test_fast_alignment_results_are_the_true_position_on_the_calibrated_machine(calibrated):
    """FRR? over GCS on the as-built machine: ids 3 and 4 (the scan and step axes' position at the
    end, mm) against the true tip (reference: the as-built platform's pose), within 1 nm for the
    calibrated controller (measured 0.05 nm over a 32 µm approach; the same comparison for the
    nominal controller misses by 5–8 nm, its kinematic error over 32 µm, so 1 nm resolves it),
    and the routine left the fibre at the coupling optimum (≤ 20 nm, measured 1.0 nm)."""
    from elastokin.align import GaussianCoupling, SimulatedBench, fibre_frames
    from elastokin.device import Controller, SimulatedPlatform

    axes = SimulatedPlatform(as_built_machine(), actuator_velocity=5.0, actuator_acceleration=1000.0)
    ctl = Controller(calibrated, axes, model="nonlinear", frames=fibre_frames(), velocity=5.0, acceleration=500.0)
    bench = SimulatedBench(ctl, GaussianCoupling(), target_pose=[0.025, -0.02, 0.025, 0.2, -0.1, 0], seed=0)
    tip_at_start = bench.fibre_tip().copy()
    session = GCSSession(AlignmentGCSDevice(bench))
    commands = b"FDR scan X 0.03 Y 0.03 L 0.001 CM 1\nFRS scan\nFDG climb X Y ML 0.01\nFRS climb\nERR?\n"
    assert session.receive(commands) == b"0\n"
    answer = session.receive(b"FRR? climb 3 climb 4\n").decode().replace(" \n", "\n").splitlines()
    reported = np.array([float(line.split("=")[1]) for line in answer])  # mm
    true_xy = (bench.fibre_tip() - tip_at_start)[:2]
    np.testing.assert_allclose(1e6 * reported, 1e6 * true_xy, rtol=0, atol=1.0)  # nm
    assert bench.alignment_error()[0] <= TARGET_NM


@pytest.mark.slow
def test_recipe_on_the_as_built_machine_over_10_placements(platform, calibrated):
    """(a) and (b) over placement seeds 0–9.  Measured: calibrated ≤ 2.0 nm, ≤ 0.0030 dB, read-back
    1.2–4.0 nm, residual tilt median 1.7 mrad; nominal ≤ 2.6 nm, ≤ 0.0038 dB, read-back 32–218 nm,
    residual tilt median 4.2 mrad; simulated time 2.1–2.8 s for both."""
    rows = {"nominal": [], "calibrated": []}
    for seed in range(10):
        for name, believed in (("nominal", platform), ("calibrated", calibrated)):
            out, read_back_nm, _ = run_recipe(believed, seed)
            f = out["final"]
            rows[name].append(
                (f["position_error_nm"], f["loss_db_vs_optimum"], read_back_nm, f["angle_error_urad"], out["elapsed_s"])
            )
    for name, r in rows.items():
        a = np.array(r)
        print(
            f"\n{name}: lateral ≤ {a[:, 0].max():.2f} nm, loss ≤ {a[:, 1].max():.4f} dB, read-back "
            f"{a[:, 2].min():.1f}–{a[:, 2].max():.1f} nm, tilt median {np.median(a[:, 3]):.0f} µrad, "
            f"time {a[:, 4].min():.2f}–{a[:, 4].max():.2f} s"
        )
    cal, nom = np.array(rows["calibrated"]), np.array(rows["nominal"])
    assert cal[:, 0].max() <= TARGET_NM and cal[:, 1].max() <= TARGET_DB and np.median(cal[:, 4]) <= TARGET_S
    assert cal[:, 2].max() <= READ_BACK_NM
    assert nom[:, 0].max() <= TARGET_NM and nom[:, 1].max() <= TARGET_DB  # closed on power: aligns anyway
    assert nom[:, 2].min() > cal[:, 2].max()  # … but every nominal record is further from the truth
