"""The TCP server on a free loopback port: PIPython interop, robustness, and a bounded load test.

The PIPython tests need the opt-in extra (``pip install -e '.[interop]'``; ``.ci/run`` installs
it) and skip with that reason where it is missing; the others speak raw GCS over sockets.
The server runs the nonlinear model on a simulated platform following the wall clock.
"""

import socket
import threading
import time

import numpy as np
import pytest

import elastokin as ek
from elastokin.cli import main
from elastokin.device import Controller, SimulatedPlatform
from elastokin.device.gcs_commands import GCSDevice
from elastokin.device.server import GCSServer
from elastokin.transforms import rotation_matrix

from . import references

RES = 1e-6  # encoder quantum, mm
HOST = "127.0.0.1"


@pytest.fixture
def served(platform):
    sim = SimulatedPlatform(platform, actuator_velocity=20.0, actuator_acceleration=400.0, realtime=True)
    ctl = Controller(platform, sim, frames=ek.Frames().zeroed(), velocity=20.0, acceleration=400.0)
    with GCSServer(GCSDevice(ctl, sensor=sim.pose_sensor()), host=HOST, port=0) as server:
        yield server, sim, ctl


def _pipython():
    return references.need("pipython")


def _connect(server):
    _pipython()
    from pipython.pidevice.gcscommands import GCSCommands
    from pipython.pidevice.gcsmessages import GCSMessages
    from pipython.pidevice.interfaces.pisocket import PISocket

    gateway = PISocket(*server.address)
    return gateway, GCSCommands(GCSMessages(gateway))


def _fk_bound(ctl, s):
    """Largest pose error (mm, deg) per axis from encoder rounding (±RES/2 on each slider),
    to first order: Σ_j |∂q_i/∂s_j| · RES/2, with the FK Jacobian by central differences."""
    h = 1e-4
    J = np.column_stack([(ctl.model.forward(s + h * e) - ctl.model.forward(s - h * e)) / (2 * h) for e in np.eye(6)])
    return np.abs(J).sum(axis=1) * RES / 2 * 1.01 + 1e-10  # 1 %: the Jacobian's own error; 1e-10: print format


# -- PIPython ------------------------------------------------------------------------------------
def test_pipython_moves_and_reads_the_platform(served):
    server, sim, ctl = served
    gateway, dev = _connect(server)
    from pipython import GCSError, pitools

    with gateway, dev:
        pitools.startup(dev)  # what hexapod scripts begin with: stop all, servo on
        assert "elastokin" in dev.qIDN() and dev.qSAI() == list("XYZUVW") == dev.qSAI_ALL()
        assert dev.HasqPOS() and dev.HasMOV() and dev.HasIsControllerReady() and dev.HasqONT()
        command = {"X": 1.5, "Y": -0.8, "Z": 0.3, "U": 0.4, "V": -0.2, "W": 1.0}
        dev.MOV(command)
        pitools.waitontarget(dev, timeout=30, polldelay=0.02)
        assert all(dev.qONT().values()) and not any(dev.IsMoving().values())
        pos = dev.qPOS()
        err = np.array([pos[a] - v for a, v in command.items()])
        assert np.all(np.abs(err) <= _fk_bound(ctl, sim.positions()))
        assert dev.qMOV() == pytest.approx(command, abs=1e-10)

        before, target = sim.true_actuators(), dev.qMOV()
        with pytest.raises(GCSError) as refused:
            dev.MOV("X", 30.0)
        assert refused.value.val == 7
        assert dev.qVMO("X", 30.0) is False and dev.qVMO("X", 1.0) is True
        time.sleep(0.05)
        np.testing.assert_array_equal(sim.true_actuators(), before)
        assert dev.qMOV() == target


def test_pipython_pivot_keeps_the_pivot_point_fixed_in_the_true_pose(served):
    server, sim, ctl = served
    gateway, dev = _connect(server)
    from pipython import pitools

    pivot = np.array([5.0, -3.0, 30.0])  # mm, platform frame
    with gateway, dev:
        dev.SPI(["R", "S", "T"], list(pivot))
        assert dev.qSPI() == pytest.approx(dict(zip("RST", pivot)))
        dev.MOV("U", 2.0)
        pitools.waitontarget(dev, timeout=30, polldelay=0.02)
        q = sim.true_pose()  # the simulated truth, which the controller never reads
        pos = dev.qPOS()  # PI's pivot convention: X Y Z is the pivot's displacement, U about it
        assert pos["U"] == pytest.approx(2.0, abs=1e-5)
        assert max(abs(pos[a]) for a in "XYZVW") < 1e-5
        reading = dev.ReadGCSCommand("IFP? X Y Z U")
    moved = q[:3] + rotation_matrix(q[3:]) @ pivot - pivot
    # encoder rounding through the FK: < 1e-6 deg of rotation × 31 mm lever + 1 nm: 0.1 µm with margin
    assert np.linalg.norm(moved) < 1e-4
    assert np.linalg.norm(q[:3]) > 0.9  # P itself swung by |(I − R)·pivot| ≈ 1.05 mm
    assert "U=2.0000" in reading and reading.count("\n") == 4


def test_pipython_stop_all_during_a_move(served):
    server, sim, ctl = served
    gateway, dev = _connect(server)
    with gateway, dev:
        dev.VLS(2.0)
        dev.MOV("X", 3.0)
        time.sleep(0.2)
        dev.StopAll(noraise=True)
        assert not any(dev.IsMoving().values())
        x = dev.qPOS("X")["X"]
        time.sleep(0.1)
        assert dev.qPOS("X")["X"] == x and 0.0 < x < 3.0 and dev.qERR() == 0


# -- raw sockets -----------------------------------------------------------------------------------
def _client(server, timeout=20.0):
    sock = socket.create_connection(server.address, timeout=timeout)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return sock


def _ask(sock, text, buf=b""):
    """Send a query, read one whole GCS answer (ends in LF not preceded by a space)."""
    sock.sendall(text.encode())
    while not (buf.endswith(b"\n") and not buf.endswith(b" \n")):
        chunk = sock.recv(65536)
        if not chunk:
            raise ConnectionError("server closed the connection")
        buf += chunk
    return buf.decode("cp1252")


def test_disconnect_mid_move_garbage_and_stopping_the_server(served):
    server, sim, ctl = served
    with _client(server) as a:
        a.sendall(b"VLS 5\nMOV X 1\n")
        assert _ask(a, "ERR?\n") == "0\n"
    rng = np.random.default_rng(3)
    with _client(server) as b:  # garbage, no LF at the end, then gone
        b.sendall(rng.integers(0, 256, 100_000, dtype=np.uint8).tobytes().replace(b"\x18", b""))
    with _client(server) as c:
        deadline = time.monotonic() + 20
        while _ask(c, "ONT? X\n") != "X=1\n":
            assert time.monotonic() < deadline
            time.sleep(0.02)
        assert abs(float(_ask(c, "POS? X\n")[2:]) - 1.0) < 1e-5
        c.sendall(b"MOV X 0\n")
        time.sleep(0.05)
        with _client(server) as d:
            server.shutdown()  # mid-move: the platform stops with the server ...
            try:  # ... which closes every connection
                assert d.recv(100) == b""
            except ConnectionResetError:
                pass
    held = sim.true_actuators()
    time.sleep(0.1)
    np.testing.assert_array_equal(sim.true_actuators(), held)
    assert sim.on_target().all()


AXES = "XYZUVW"


def test_load_8_clients_1000_queries_each(served):
    """8 clients × 1,000 POS? at once: every answer arrives, on the right connection, whole."""
    server, sim, ctl = served
    with _client(server) as s:
        s.sendall(b"MOV X 0.5 W 0.2\n")
        deadline = time.monotonic() + 20
        while _ask(s, "ONT? X\n") != "X=1\n":
            assert time.monotonic() < deadline
            time.sleep(0.02)
        expected = dict(line.split("=") for line in _ask(s, "POS?\n").replace(" \n", "\n").split())
    n_clients, n_queries = 8, 1000
    latencies = [[] for _ in range(n_clients)]
    failures = []

    def client(k):
        try:
            with _client(server) as sock:
                for i in range(n_queries):
                    axes = AXES[(k + i) % 6 :] or "X"  # each client asks different axes: a mix-up shows
                    t0 = time.perf_counter()
                    answer = _ask(sock, f"POS? {' '.join(axes)}\n")
                    latencies[k].append(time.perf_counter() - t0)
                    want = " \n".join(f"{a}={expected[a]}" for a in axes) + "\n"
                    if answer != want:
                        failures.append((k, i, answer))
                        return
        except Exception as exc:  # reported below
            failures.append((k, -1, repr(exc)))

    threads = [threading.Thread(target=client, args=(k,)) for k in range(n_clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not failures, failures[:3]
    lat = np.concatenate(latencies)
    assert lat.size == n_clients * n_queries  # none lost
    p50, p99 = np.percentile(lat, [50, 99]) * 1e3
    print(f"\nPOS? latency over {lat.size} queries, {n_clients} clients: p50 {p50:.2f} ms, p99 {p99:.2f} ms")


def test_serve_cli_rejects_a_busy_port(capsys):
    with socket.socket() as busy:
        busy.bind((HOST, 0))
        busy.listen()
        assert main(["serve", "--model", "linear", "--port", str(busy.getsockname()[1])]) == 2
    assert "choose another --port" in capsys.readouterr().err
    assert main(["serve", "--platform", "no-such.toml"]) == 2


def test_elastokin_serve_runs_and_stops_on_ctrl_c():
    """The CLI as a user starts it: announces its address, answers GCS, exits 0 on SIGINT."""
    import select
    import signal
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "elastokin", "serve", "--port", "0", "--model", "linear"],
        stderr=subprocess.PIPE,
        text=True,
        # a test run in a background job inherits SIGINT ignored, and Python keeps it ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        line, deadline = "", time.monotonic() + 300  # kernels load from the on-disk cache
        while " on 127.0.0.1:" not in line:
            assert time.monotonic() < deadline and proc.poll() is None, line
            if select.select([proc.stderr], [], [], 1.0)[0]:
                line = proc.stderr.readline()
        port = int(line.split("127.0.0.1:")[1].split(",")[0])
        with socket.create_connection((HOST, port), timeout=20) as s:
            assert _ask(s, "*IDN?\n").startswith("elastokin, ")
            assert _ask(s, "MOV X 0.2\nERR?\n") == "0\n"
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
