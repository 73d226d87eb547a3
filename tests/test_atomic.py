"""Atomic outputs (issue 18 item 2): a failed or interrupted write leaves the old file or none,
never a truncated one, and no temporary file behind — SIGTERM sent to real processes mid-write."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from elastokin._atomic import Terminated, atomic_path, atomic_write, temporary_files, terminate_on_sigterm, write_text
from elastokin.cli import main
from elastokin.errors import ConfigError

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = SRC + os.pathsep + env.get("PYTHONPATH", "")
    return env


def test_success_replaces_and_leaves_no_temporary(tmp_path):
    f = tmp_path / "a.txt"
    f.write_text("old\n")
    write_text(f, "new\n")
    assert f.read_text() == "new\n" and temporary_files(tmp_path) == []


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt(), Terminated(), SystemExit(1)])
def test_failure_mid_write_keeps_the_old_file(tmp_path, exc):
    f = tmp_path / "a.csv"
    f.write_text("old\n")
    with pytest.raises(type(exc)):
        with atomic_write(f) as fh:
            fh.write("half of a new fi")
            raise exc
    assert f.read_text() == "old\n" and temporary_files(tmp_path) == []
    g = tmp_path / "new.csv"
    with pytest.raises(type(exc)):
        with atomic_path(g) as tmp:
            tmp.write_text("partial")
            raise exc
    assert not g.exists() and temporary_files(tmp_path) == []


def test_missing_folder_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="does not exist; create it"):
        write_text(tmp_path / "no" / "such" / "a.txt", "x")


def test_permissions_follow_the_umask(tmp_path):
    f = write_text(tmp_path / "a.txt", "x")
    umask = os.umask(0)
    os.umask(umask)
    assert f.stat().st_mode & 0o777 == 0o666 & ~umask


def test_sigterm_handler_is_restored():
    before = signal.getsignal(signal.SIGTERM)
    with terminate_on_sigterm():
        assert signal.getsignal(signal.SIGTERM) is not before
        with pytest.raises(Terminated):
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)  # the handler raises here, in the main thread
    assert signal.getsignal(signal.SIGTERM) is before


def _wait_for_temporary(proc, folder, timeout=300.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if temporary_files(folder):
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.002)
    return False


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_sigterm_during_a_slow_write_leaves_the_old_file(tmp_path):
    """A writer that takes seconds (chunks with pauses), in its own process, SIGTERM mid-way."""
    out = tmp_path / "out.csv"
    out.write_text("old,file\n")
    script = textwrap.dedent(
        f"""
        import sys, time
        from elastokin._atomic import atomic_write, terminate_on_sigterm
        try:
            with terminate_on_sigterm(), atomic_write({str(out)!r}) as fh:
                for k in range(1000):
                    fh.write("row %d\\n" % k)
                    fh.flush()
                    time.sleep(0.01)
        except KeyboardInterrupt:
            sys.exit(143)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], env=_env(), stderr=subprocess.PIPE, text=True)
    assert _wait_for_temporary(proc, tmp_path), "the writer finished before it could be interrupted"
    time.sleep(0.2)  # some rows written to the temporary file
    assert temporary_files(tmp_path)[0].stat().st_size > 0
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 143, proc.stderr.read()
    assert out.read_text() == "old,file\n"
    assert temporary_files(tmp_path) == []


@pytest.mark.parametrize(
    "signum, code, name", [(signal.SIGTERM, 143, "SIGTERM"), (signal.SIGINT, 130, "Ctrl-C")], ids=["SIGTERM", "SIGINT"]
)
def test_signal_during_a_long_trajectory_write_from_the_cli(tmp_path, signum, code, name):
    """``elastokin trajectory`` writing ~2·10⁵ rows: SIGTERM (SIGINT, Ctrl-C) while the temporary
    file is being written gives exit 143 (130), one sentence, the old file intact and no temporary file."""
    out = tmp_path / "t.csv"
    out.write_text("old\n")
    argv = ["trajectory", "line", "--to", "10", "0", "0", "0", "0", "0", "--model", "rigid"]
    argv += ["--rate", "100000", "--max-samples", "0", "-o", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "elastokin", *argv],
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,  # a test run in a background job inherits SIGINT ignored
    )
    assert _wait_for_temporary(proc, tmp_path), "the trajectory was written before it could be interrupted"
    proc.send_signal(signum)
    got = proc.wait(timeout=120)
    err = proc.stderr.read()
    assert got == code, err
    assert [ln for ln in err.splitlines() if ln.strip()] == [
        f"elastokin: interrupted by {name}; no partial output file was left"
    ]
    assert out.read_text() == "old\n"
    assert temporary_files(tmp_path) == []


def test_cli_writes_the_new_file_whole(tmp_path):
    out = tmp_path / "t.csv"
    out.write_text("old\n")
    argv = ["trajectory", "line", "--to", "0.5", "0", "0", "0", "0", "0", "--model", "rigid", "-o", str(out)]
    assert main(argv) == 0
    lines = out.read_text().splitlines()
    assert lines[0].startswith("t,x,y,z") and len(lines) > 100
    rows = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    assert rows[-1, 1] == 0.5  # the end point, exactly
    assert temporary_files(tmp_path) == []


def test_a_failing_run_leaves_the_old_file(tmp_path, capsys):
    """A trajectory refused by a limit (exit 3) and a workspace slice whose plot folder does not
    exist (exit 2, the CSV already written whole or not at all)."""
    out = tmp_path / "t.csv"
    out.write_text("old\n")
    code = main(["trajectory", "circle", "--radius", "40", "--model", "rigid", "-o", str(out)])
    assert code == 3 and out.read_text() == "old\n"
    ws = tmp_path / "ws.csv"
    ws.write_text("old\n")
    code = main(
        ["workspace", "slice", "--model", "rigid", "--grid", "x", "-1", "1", "3", "--grid", "y", "-1", "1", "3"]
        + ["--plot", str(tmp_path / "missing" / "p.png"), "-o", str(ws)]
    )
    assert code == 2 and "does not exist" in capsys.readouterr().err
    assert ws.read_text() == "old\n" and temporary_files(tmp_path) == []


def test_parquet_stream_is_atomic(tmp_path):
    pytest.importorskip("pyarrow")
    from elastokin.sweep.parquet import ParquetStream

    f = tmp_path / "s.parquet"
    f.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        with ParquetStream(f, {"kind": "test"}) as stream:
            stream.write({"a": np.arange(3.0)})
            raise RuntimeError("interrupted between row groups")
    assert f.read_bytes() == b"old" and temporary_files(tmp_path) == []
    with ParquetStream(f, {"kind": "test"}) as stream:
        stream.write({"a": np.arange(3.0)})
        stream.write({"a": np.arange(3.0, 5.0)})
    import pyarrow.parquet as pq

    assert pq.read_table(f).column("a").to_pylist() == [0.0, 1.0, 2.0, 3.0, 4.0]
    assert temporary_files(tmp_path) == []


def test_sigterm_while_the_temporary_file_is_created_is_deferred(tmp_path):
    """The handler only records a SIGTERM inside atomic_path's critical section; it is raised
    when the section ends, with the temporary file removed (the race the CLI test can hit)."""
    from elastokin import _atomic

    with terminate_on_sigterm():
        _atomic._defer()
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.05)  # would raise here without the deferral
        assert _atomic._undefer() == signal.SIGTERM
        _atomic._defer()  # a signal inside atomic_write's __enter__: raised at its end, file removed
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.05)
        finally:
            signum = _atomic._undefer()
        assert signum == signal.SIGTERM and _atomic._DEFER == [0, None]
        f = tmp_path / "a.txt"
        with pytest.raises(Terminated):
            with atomic_write(f) as fh:
                fh.write("x")
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(5)
    assert not f.exists() and temporary_files(tmp_path) == []


@pytest.fixture
def python_sigint_handler():
    """Python's own Ctrl-C handler installed (a test run as a background job has SIGINT ignored)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_sigint_while_the_temporary_file_is_created_is_deferred(tmp_path, python_sigint_handler):
    """Ctrl-C (SIGINT) is deferred in the same critical section as SIGTERM and raised as a
    ``KeyboardInterrupt`` (not :class:`Terminated`: the CLI reports Ctrl-C, exit 130) when it ends,
    the temporary file removed; outside it, it interrupts at once; the handler is restored."""
    from elastokin import _atomic

    with terminate_on_sigterm():
        assert signal.getsignal(signal.SIGINT) is not signal.default_int_handler
        _atomic._defer()
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # would raise here without the deferral
        assert _atomic._undefer() == signal.SIGINT
        f = tmp_path / "a.txt"
        original = _atomic.tempfile.mkstemp

        def mkstemp_then_ctrl_c(*args, **kwargs):  # the signal arrives inside atomic_path.__enter__
            made = original(*args, **kwargs)
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            return made

        _atomic.tempfile.mkstemp = mkstemp_then_ctrl_c
        try:
            with pytest.raises(KeyboardInterrupt) as info:
                with atomic_write(f):
                    pass  # never reached: raised as the deferral ends
        finally:
            _atomic.tempfile.mkstemp = original
        assert not isinstance(info.value, Terminated) and _atomic._DEFER == [0, None]
        assert not f.exists() and temporary_files(tmp_path) == []
        with pytest.raises(KeyboardInterrupt):
            with atomic_write(f) as fh:
                fh.write("x")
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(5)
        assert not f.exists() and temporary_files(tmp_path) == []
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
