"""Fast alignment over GCS: FDR / FDG / FRS / FRP? / FRR? / FRH? / TCI? on the simulated bench.

Sans-I/O (bytes into a GCSSession, the answers back) against the bench's truth, the errors each
malformed command latches, and PIPython driving a TCP server through examples/align_gcs.py
(opt-in: the ``interop`` extra).
"""

import runpy
from pathlib import Path

import numpy as np
import pytest

import elastokin as ek
from elastokin.align import GaussianCoupling, SimulatedBench, fibre_frames
from elastokin.align.gcs import RESULT_IDS, AlignmentGCSDevice
from elastokin.device.gcs import GCSSession

from . import references

GAP = 0.025  # mm
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def platform():
    return ek.load_platform("hou-6pss")


def make_session(platform, target, *, channels=1, seed=0):
    from elastokin.device import Controller, SimulatedPlatform

    axes = SimulatedPlatform(platform, actuator_velocity=5.0, actuator_acceleration=1000.0)
    ctl = Controller(platform, axes, model="nonlinear", frames=fibre_frames(), velocity=5.0, acceleration=500.0)
    bench = SimulatedBench(ctl, GaussianCoupling(), target_pose=target, seed=seed, channels=channels)
    device = AlignmentGCSDevice(bench, sensor=axes.pose_sensor())
    return GCSSession(device), bench, device


def true_xy(bench, tip_at_start) -> np.ndarray:
    """Where the simulated machine really put the fibre tip, in the command frame's x and y, mm.

    The truth, not the controller: the bench's true tip (the simulated platform's equilibrium at the
    true slider positions, through the tool transform) minus where it was when the bench was built
    (the sliders at home, command pose 0); :func:`fibre_frames`' work frame has the home frame's axes.
    """
    return (bench.fibre_tip() - tip_at_start)[:2]


def ask(session, text) -> str:
    return session.receive(text.encode()).decode("cp1252")


def answer_dict(text) -> dict:
    """``"scan 1=1 \\nscan 3=0.006\\n"`` → ``{("scan", "1"): "1", ("scan", "3"): "0.006"}``."""
    out = {}
    for line in text.replace(" \n", "\n").splitlines():
        key, value = line.split("=")
        out[tuple(key.split())] = value
    return out


def test_area_scan_then_gradient_search_over_gcs(platform):
    """FRR? against the simulated machine's truth: ids 3 and 4 are where the fibre tip really is (the
    true pose, to 1 nm: the encoders' resolution; the controller here believes the machine's own
    platform, so only quantisation and settling separate them) and where the coupling peaks — the
    target's lateral placement (6, 4) µm, on the fibre's axis since neither is tilted (no coupling
    formula involved) — to 50 nm after the Gaussian-fit area scan (as area_scan's test) and 20 nm
    after the gradient search (the issue's target)."""
    session, bench, _ = make_session(platform, [0.006, 0.004, GAP, 0, 0, 0])
    tip_at_start = bench.fibre_tip().copy()
    assert ask(session, "FDR scan X 0.03 Y 0.03 L 0.001 CM 1\nERR?\n") == "0\n"
    assert ask(session, "FRS scan\nERR?\n") == "0\n"
    assert ask(session, "FRP? scan\n") == "scan=0\n"  # ran to its end on the simulated clock
    res = answer_dict(ask(session, "FRR? scan 1 scan 3 scan 4 scan 5\n"))
    assert res[("scan", "1")] == "1"
    reported = np.array([float(res[("scan", k)]) for k in "34"])  # mm
    np.testing.assert_allclose(1e6 * reported, 1e6 * true_xy(bench, tip_at_start), rtol=0, atol=1.0)  # nm
    np.testing.assert_allclose(1e6 * reported, [6000.0, 4000.0], rtol=0, atol=50.0)  # nm
    assert bench.alignment_error()[0] < 50.0
    assert 0.1 < float(res[("scan", "5")]) < 2.0  # simulated seconds: a 30 µm raster at 2 mm/s, 21 lines

    assert ask(session, "FDG climb X Y ML 0.01 MIA 0.002 F 10\nFRS climb\nERR?\n") == "0\n"
    res = answer_dict(ask(session, "FRR? climb\n"))
    assert set(k for _, k in res) == {str(k) for k in RESULT_IDS}
    assert res[("climb", "1")] == "1" and bench.alignment_error()[0] < 20.0  # nm, the target
    reported = np.array([float(res[("climb", k)]) for k in "34"])  # mm
    np.testing.assert_allclose(1e6 * reported, 1e6 * true_xy(bench, tip_at_start), rtol=0, atol=1.0)  # nm
    np.testing.assert_allclose(1e6 * reported, [6000.0, 4000.0], rtol=0, atol=20.0)  # nm
    # the end value is the optimum's power (mW), to the noise of a 12-reading mean and < 0.01 dB
    assert float(res[("climb", "6")]) == pytest.approx(bench.optimum_power() / 1e-3, rel=3e-3)
    tci = ask(session, "TCI? 1\n")
    assert tci.startswith("1=") and float(tci[2:]) == pytest.approx(
        bench.optimum_power() / 1e-3, rel=5e-3
    )  # one reading, 0.1 % noise


def test_input_channels_and_help(platform):
    session, bench, _ = make_session(platform, [0, 0, GAP, 0, 0, 0.3], channels=2)
    lines = ask(session, "TCI?\n").replace(" \n", "\n").splitlines()
    assert [line.split("=")[0] for line in lines] == ["1", "2"]
    p1, p2 = (float(line.split("=")[1]) for line in lines)
    assert p1 > p2 > 0  # channel 2 is 0.66 µm off: ≈ 0.85 dB down (test_align_array.py)
    assert "FDR <RoutineName>" in ask(session, "HLP?\n") and "TCI?" in ask(session, "HLP?\n")
    help_lines = ask(session, "FRH?\n").replace(" \n", "\n").splitlines()
    assert help_lines[0].startswith("FRR? result ids") and len(help_lines) == 1 + len(RESULT_IDS)
    # the area scan on input 2 finds channel 2's peak
    assert ask(session, "FDR two X 0.03 Y 0.03 A 2\nFRS two\nERR?\n") == "0\n"
    assert bench.alignment_error(2)[0] < 50.0


@pytest.mark.parametrize(
    "command, code",
    [
        ("FDR s Z 0.03 Y 0.03", 15),  # not a lateral axis
        ("FDR s X 0.03 X 0.03", 15),  # the same axis twice
        ("FDR s X 0.03 Y", 24),  # too few parameters
        ("FDR s X -0.03 Y 0.03", 17),  # negative range
        ("FDR s X 0.03 Y 0.03 Q 1", 1),  # unknown option
        ("FDR s X 0.03 Y 0.03 L", 1),  # an option without its value
        ("FDR s X 0.03 Y 0.03 CM 7", 17),
        ("FDR s X 0.03 Y 0.03 A 3", 17),  # no input channel 3 on a single-channel bench
        ("FDR 0 X 0.03 Y 0.03", 17),  # PI: a routine name must not be 0
        ("FDG g X Y ML 0", 17),  # continuous tracking is not offered
        ("FDG g X Y MIA abc", 1),
        ("FRS nothing", 17),  # not defined
        ("FRS", 24),
        ("FRR? nothing 1", 17),
        ("TCI? 2", 17),
        ("SPI R 1", 9),  # the pivot is the fibre tip
    ],
)
def test_malformed_commands_latch_their_error(platform, command, code):
    session, bench, _ = make_session(platform, [0, 0, GAP, 0, 0, 0])
    assert ask(session, command + "\n") == ""  # a failed command answers nothing
    assert ask(session, "ERR?\n") == f"{code}\n"


def test_results_before_the_run_and_a_scan_beyond_the_stroke(platform):
    session, bench, device = make_session(platform, [0, 0, GAP, 0, 0, 0])
    ask(session, "FDR far X 40 Y 0.03\n")
    assert ask(session, "FRR? far 1\n") == "" and ask(session, "ERR?\n") == "17\n"  # not run yet
    before = bench.axes.true_actuators()
    assert ask(session, "FRS far\nERR?\n") == "7\n"  # a 40 mm raster leaves the stroke: refused
    np.testing.assert_array_equal(bench.axes.true_actuators(), before)  # nothing moved
    assert "stroke" in device.last_refusal or "limit" in device.last_refusal.lower()


def test_mov_settles_on_the_simulated_clock(platform):
    session, bench, _ = make_session(platform, [0, 0, GAP, 0, 0, 0])
    assert ask(session, "MOV X 0.01 Y -0.005\nERR?\n") == "0\n"
    assert ask(session, "ONT? X\n") == "X=1\n"
    pos = dict(line.split("=") for line in ask(session, "POS? X Y\n").replace(" \n", "\n").splitlines())
    assert float(pos["X"]) == pytest.approx(0.01, abs=1e-5) and float(pos["Y"]) == pytest.approx(-0.005, abs=1e-5)


def test_pipython_example_aligns_through_the_server(platform):
    """examples/align_gcs.py with PIPython against a TCP server on a free port: a coarse spiral area
    scan, a fine Gaussian-fit raster and a gradient search, then the results read with qFRR."""
    references.need("pipython")
    from elastokin.device.server import GCSServer

    session, bench, device = make_session(platform, [0.025, -0.02, GAP, 0.2, -0.1, 0], seed=7)
    tip_at_start = bench.fibre_tip().copy()
    with GCSServer(device, host="127.0.0.1", port=0) as server:
        results = runpy.run_path(str(EXAMPLES / "align_gcs.py"))["main"](*server.address)
    assert results["coarse"][1] == "1" and results["fine"][1] == "1" and results["climb"][1] == "1"
    assert bench.alignment_error()[0] < 20.0  # nm
    # qFRR's X and Y of the end (mm, 10 digits over the wire) are where the tip truly is, to the 1 nm encoders
    reported = np.array([float(results["climb"][3]), float(results["climb"][4])])
    np.testing.assert_allclose(1e6 * reported, 1e6 * true_xy(bench, tip_at_start), rtol=0, atol=1.0)  # nm
    assert float(results["climb"][6]) == pytest.approx(bench.optimum_power() / 1e-3, rel=3e-3)


def test_serve_align_builds_the_bench_server_and_rejects_bad_input(capsys):
    """``elastokin serve --align``: the options build the alignment bench behind the server (raw GCS
    over loopback: FDR, FRS, FRR?), malformed array options are exit 2 before anything listens."""
    import socket

    from elastokin.cli import build_parser, main
    from elastokin.cli.serve import build_server

    args = build_parser().parse_args(
        ["serve", "--align", "--offset", "0.004", "0.003", "0", "0", "0", "0", "--port", "0", "--max-line", "512"]
    )
    server = build_server(args)
    assert server.max_line == 512  # --max-line applies to the bench server too (it was dropped)
    with server, socket.create_connection(server.address, timeout=60) as s:
        s.sendall(b"FDR a X 0.03 Y 0.03\nFRS a\nFRR? a 1\n")
        buf = b""
        while not buf.endswith(b"\n"):
            buf += s.recv(4096)
        assert buf == b"a 1=1\n"
        assert abs(server.device.bench.alignment_error()[0]) < 50.0  # nm: the Gaussian fit of the area scan
    assert main(["serve", "--align", "--channels", "0", "--port", "0"]) == 2
    assert main(["serve", "--align", "--pitch", "-1", "--port", "0"]) == 2
    assert main(["serve", "--align", "--seed", "-1", "--port", "0"]) == 2
    assert "--channels" in capsys.readouterr().err


def test_middle_positions_and_return_to_start(platform):
    """MP1/MP2 centre the scan away from the current pose; ST 2 returns there afterwards while the
    results keep the estimate: the target's lateral offset (zero tilt: the optimum is on its axis)."""
    session, bench, _ = make_session(platform, [0.021, -0.017, GAP, 0, 0, 0])
    tip_at_start = bench.fibre_tip().copy()
    assert ask(session, "FDR s X 0.03 Y 0.03 MP1 0.02 MP2 -0.02 ST 2\nFRS s\nERR?\n") == "0\n"
    res = answer_dict(ask(session, "FRR? s 1 s 3 s 4\n"))
    assert res[("s", "1")] == "1"
    np.testing.assert_allclose([float(res[("s", "3")]), float(res[("s", "4")])], [0.021, -0.017], atol=50e-6)
    # back at the start: the true tip (not the commanded pose) within the encoders' 1 nm
    np.testing.assert_allclose(1e6 * true_xy(bench, tip_at_start), 0.0, atol=1.0)  # nm
