"""The GCS protocol layer, tested by feeding bytes to a session over a real controller.

The controller uses the linear model here (cheap setpoints; the simulated truth is always the
nonlinear model) on a simulated platform in simulated time; a nonlinear-model controller is
driven through TCP in ``test_device_server.py``.
"""

import numpy as np
import pytest

import elastokin as ek
from elastokin.device import Controller, SimulatedPlatform
from elastokin.device.gcs import MAX_LINE, GCSSession
from elastokin.device.gcs_commands import GCSDevice

REQUIRED = [
    "*IDN?",
    "CSV?",
    "ERR?",
    "SAI?",
    "HLP?",
    "MOV",
    "MOV?",
    "MVR",
    "POS?",
    "ONT?",
    "VLS",
    "VLS?",
    "TMN?",
    "TMX?",
    "SVO?",
    "FRF?",
    "STP",
    "HLT",
    "#5",
    "#7",
    "#24",
    "SPI",
    "SPI?",
    "VMO?",
    "IFP?",
]


@pytest.fixture
def rig(platform):
    sim = SimulatedPlatform(platform, actuator_velocity=10.0, actuator_acceleration=100.0, seed=1)
    ctl = Controller(platform, sim, model="linear", frames=ek.Frames().zeroed(), velocity=5.0, servo_rate=200.0)
    device = GCSDevice(ctl, sensor=sim.pose_sensor())
    return sim, ctl, device, GCSSession(device)


def ask(session, text) -> str:
    return session.receive(text.encode("cp1252") if isinstance(text, str) else text).decode("cp1252")


def values(answer) -> dict:
    """``"X=1 \\nY=2\\n"`` → ``{"X": 1.0, "Y": 2.0}``, checking the GCS line endings."""
    assert answer.endswith("\n") and not answer.endswith(" \n")
    lines = answer[:-1].split(" \n")
    assert all("\n" not in line for line in lines)
    return {k: float(v) for k, v in (line.split("=") for line in lines)}


def test_identification_and_syntax_version(rig):
    *_, s = rig
    idn = ask(s, "*IDN?\n")
    assert idn.endswith("\n") and "\n" not in idn[:-1] and len(idn.split(",")) == 4
    assert float(ask(s, "CSV?\n")) == 2.0
    assert ask(s, "SAI?\n") == "X \nY \nZ \nU \nV \nW\n" == ask(s, "SAI? ALL\n")


def test_help_lists_every_command_as_clients_parse_it(rig):
    *_, s = rig
    lines = ask(s, "HLP?\n").splitlines()
    commands = [line.split()[0] for line in lines[1:-1]]  # first and last lines are framing
    assert lines[-1].strip() == "end of help"
    assert set(REQUIRED) <= set(commands)
    assert any("stress" in line for line in lines if line.startswith("MOV "))


def test_lines_split_over_packets_and_several_in_one(rig):
    *_, s = rig
    assert ask(s, "PO") == "" and ask(s, "S? X\r") == "" and values(ask(s, "\n")) == {"X": 0.0}
    assert ask(s, "MOV X 0.1\nERR?\nMOV? X\n") == "0\nX=0.1000000000\n"


def test_errors_latch_until_read(rig):
    *_, s = rig
    cases = {
        "FOO 1\n": 2,
        "MOV X abc\n": 1,
        "MOV X\n": 1,
        "MOV Q 1\n": 15,
        "POS? Q\n": 15,
        "MOV X 1 X 2\n": 22,
        "VLS -1\n": 8,
        "VLS\n": 24,
        "SAI? NONE\n": 1,
        "MOV X nan\n": 1,
    }
    for line, code in cases.items():
        assert ask(s, line) == "", line
        assert ask(s, "ERR?\n") == f"{code}\n", line
        assert ask(s, "ERR?\n") == "0\n"


def test_single_byte_commands(rig):
    sim, ctl, _, s = rig
    assert ask(s, b"\x05") == "0\n"
    assert s.receive(b"\x07") == b"\xb1\n"
    ask(s, "MOV X 1\n")
    assert ask(s, b"\x05") == "3F\n"
    assert ask(s, b"\x18") == "" and ask(s, "ERR?\n") == "10\n"
    assert not ctl.moving


def test_garbage_and_overlong_lines_are_absorbed(rig):
    *_, s = rig
    rng = np.random.default_rng(7)
    garbage = rng.integers(0, 256, 200_000, dtype=np.uint8).tobytes()
    for k in range(0, len(garbage), 1000):
        s.receive(garbage[k : k + 1000])
        assert len(s._buffer) <= MAX_LINE
    ask(s, "\nERR?\n")
    assert ask(s, b"A" * (3 * MAX_LINE) + b"\n") == "" and ask(s, "ERR?\n") == "3\n"
    assert ask(s, b"B" * (MAX_LINE + 5)) == "" and len(s._buffer) <= MAX_LINE
    assert ask(s, b"still the long line\n*IDN?\n").startswith("elastokin")


def test_move_wait_and_read_back(rig):
    sim, ctl, _, s = rig
    ask(s, "MOV X 1 Z 0.5 W 0.3\n")
    assert ask(s, "ERR?\n") == "0\n"
    assert values(ask(s, "ONT?\n")) == dict.fromkeys("XYZUVW", 0.0)
    assert ctl.wait(timeout=10.0)
    assert values(ask(s, "ONT? X W\n")) == {"X": 1.0, "W": 1.0}
    target = np.array(list(values(ask(s, "MOV?\n")).values()))
    np.testing.assert_array_equal(target, [1, 0, 0.5, 0, 0, 0.3])
    pos = np.array(list(values(ask(s, "POS?\n")).values()))
    # encoders quantised to 1 nm; the linear FK gain is below 3 mm/mm (rotations 0.1 deg/mm)
    np.testing.assert_allclose(pos, target, atol=5e-6)
    ask(s, "MVR Y 0.2\n")
    assert values(ask(s, "MOV? Y\n")) == {"Y": 0.2}


def test_refused_move_moves_nothing(rig):
    sim, ctl, device, s = rig
    before = sim.true_actuators()
    assert ask(s, "VMO? X 30\n") == "0\n" and ask(s, "VMO? X 3\n") == "1\n"
    assert ask(s, "MOV X 30\n") == "" and ask(s, "ERR?\n") == "7\n"
    assert "stroke" in device.last_refusal
    sim.sleep(1.0)
    np.testing.assert_array_equal(sim.true_actuators(), before)
    assert values(ask(s, "MOV? X\n")) == {"X": 0.0}


def test_stress_refusal_maps_to_out_of_limits(platform):
    """A platform whose flexures may carry only 30 MPa refuses a 3 mm move by the stress limit."""
    weak = _with_yield(platform, 45.0)  # /1.5 → 30 MPa allowable
    sim = SimulatedPlatform(weak, actuator_velocity=10.0, actuator_acceleration=100.0)
    device = GCSDevice(Controller(weak, sim, model="linear", servo_rate=200.0))
    s = GCSSession(device)
    assert ask(s, "MOV X 3\n") == "" and ask(s, "ERR?\n") == "7\n"
    assert "stress" in device.last_refusal
    np.testing.assert_array_equal(sim.true_actuators(), np.zeros(6))


def test_stop_during_a_streamed_move(rig):
    sim, ctl, _, s = rig
    ask(s, "MOV X 2\n")
    for _ in range(60):  # 0.3 s of a ≈ 0.5 s move
        sim.sleep(0.005)
        ctl.tick()
    assert ctl.moving
    ask(s, "STP\n")
    assert ask(s, "ERR?\n") == "10\n" and not ctl.moving
    held = sim.true_actuators()
    sim.sleep(1.0)
    ctl.tick()
    np.testing.assert_array_equal(sim.true_actuators(), held)
    x = values(ask(s, "POS? X\n"))["X"]
    assert 0.1 < x < 1.9 and values(ask(s, "MOV? X\n"))["X"] == pytest.approx(x, abs=1e-12)


def test_pivot_and_velocity(rig):
    sim, ctl, _, s = rig
    assert values(ask(s, "SPI?\n")) == {"R": 0.0, "S": 0.0, "T": 0.0}
    ask(s, "SPI T 20\n")
    assert ask(s, "ERR?\n") == "0\n" and values(ask(s, "SPI? T\n")) == {"T": 20.0}
    ask(s, "MOV U 1\n")
    ctl.wait()
    ask(s, "SPI T 0\n")
    assert ask(s, "ERR?\n") == "9\n"
    ask(s, "VLS 3\n")
    assert float(ask(s, "VLS?\n")) == 3.0


def test_travel_range_brackets_home(rig):
    *_, s = rig
    lo, hi = values(ask(s, "TMN?\n")), values(ask(s, "TMX?\n"))
    for axis in "XYZUVW":
        assert lo[axis] < 0 < hi[axis]
    assert ask(s, "VMO? X %.6f\n" % (hi["X"] - 1e-3)) == "1\n"
    assert ask(s, "VMO? X %.6f\n" % (hi["X"] + 1e-3)) == "0\n"


def _with_yield(platform, strength):
    import tomllib

    data = tomllib.loads(platform.to_toml())
    for m in data["materials"].values():
        if "yield_strength" in m:
            m["yield_strength"] = strength
    return ek.platform_from_dict(data, source="weak flexures")
