"""The FEA fault story (issue 18 item 5), each through the real ``elastokin fea`` and real ccx:
ccx missing, ccx killed mid-run, a deck that does not converge, a full disk in the work folder,
a ``--keep`` folder that already holds files.  Each: the exit code, one sentence on stderr, the
work folder removed unless ``--keep``, and no stale result reused (cache included)."""

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

import elastokin as ek
from elastokin.cli import main
from elastokin.fea.cache import CACHE_FORMAT, FEACache

from . import references

pytestmark = pytest.mark.fea
SRC = str(Path(__file__).resolve().parents[1] / "src")
needs_ccx = pytest.mark.usefixtures("calculix")


@pytest.fixture
def calculix():
    return references.need("calculix")


@pytest.fixture
def openseespy():
    return references.need("openseespy")


POSE = ["fea", "ik", "--pose", "1", "0", "0", "0", "0", "0"]


@pytest.fixture
def workroot(tmp_path, monkeypatch):
    """TMPDIR of this test: the FEA work folders go here, so what is left behind can be seen."""
    root = tmp_path / "tmp"
    root.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(root))
    return root


def _sentence(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_ccx_missing(workroot, monkeypatch, capsys):
    monkeypatch.setenv("PATH", str(workroot))
    assert main(POSE + ["--linear"]) == 1
    line = _sentence(capsys.readouterr().err)
    assert "'ccx' not found on PATH" in line and "apt-get install calculix-ccx" in line
    assert list(workroot.iterdir()) == []


def _children(pid):
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            name = stat.read_text().split("(", 1)[1].rsplit(")", 1)[0]
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append((int(stat.parent.name), name))
    return out


def _cmdline(pid) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def _kill_child_mid_run(tmp_path, extra_args, is_solver, solver_name):
    """Run ``elastokin fea ik`` (plus ``extra_args``), SIGKILL its first child for which
    ``is_solver(pid, name)`` holds, and check the outcome: exit 1, one sentence naming the solver
    and the signal, nothing read, the work folder removed."""
    root = tmp_path / "tmp"
    root.mkdir()
    env = dict(os.environ, TMPDIR=str(root), PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen(
        [sys.executable, "-m", "elastokin", *POSE, *extra_args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    child = None
    t0 = time.monotonic()
    while child is None and proc.poll() is None and time.monotonic() - t0 < 300:
        child = next((pid for pid, name in _children(proc.pid) if is_solver(pid, name)), None)
        time.sleep(0.01)
    assert child is not None, f"{solver_name} never started (or finished before it could be killed)"
    os.kill(child, signal.SIGKILL)
    assert proc.wait(timeout=120) == 1
    line = _sentence(proc.stderr.read())
    assert f"{solver_name} was killed by SIGKILL during the inverse analysis" in line
    assert "nothing was read" in line
    assert list(root.iterdir()) == []  # the work folder is gone


@needs_ccx
def test_ccx_killed_mid_run(tmp_path):
    """The test kills the real ccx child of a running ``elastokin fea ik`` with SIGKILL."""
    _kill_child_mid_run(tmp_path, [], lambda pid, name: name == "ccx", "CalculiX")


@pytest.mark.usefixtures("openseespy")
def test_opensees_killed_mid_run(tmp_path):
    """The test kills the OpenSees worker process of a running ``elastokin fea ik --solver opensees``."""
    _kill_child_mid_run(
        tmp_path, ["--solver", "opensees"], lambda pid, name: "elastokin.fea.opensees" in _cmdline(pid), "OpenSees"
    )


@needs_ccx
def test_deck_that_does_not_converge(workroot, capsys):
    """A minimum increment of 0.9 of the step with 3 increments cannot follow a 6 mm, 3° move."""
    argv = ["fea", "ik", "--pose", "6", "0", "0", "0", "0", "3", "--increments", "1", "0.9", "1"]
    assert main(argv + ["--max-increments", "3"]) == 1
    line = _sentence(capsys.readouterr().err)
    assert "CalculiX did not converge on the inverse analysis" in line
    assert "increment size smaller than minimum" in line and "--keep DIR" in line
    assert list(workroot.iterdir()) == []


@needs_ccx
def test_keep_folder_holding_files_is_refused_and_untouched(tmp_path, capsys):
    keep = tmp_path / "job"
    keep.mkdir()
    (keep / "elastokin.dat").write_text("a stale result of another run\n")
    assert main(POSE + ["--linear", "--keep", str(keep)]) == 2
    line = _sentence(capsys.readouterr().err)
    assert f"--keep folder {keep} already holds 1 file(s) (elastokin.dat)" in line
    assert sorted(p.name for p in keep.iterdir()) == ["elastokin.dat"]
    assert (keep / "elastokin.dat").read_text() == "a stale result of another run\n"
    # with workers (jobs in keep/part-k) the check is made before any job
    with pytest.raises(ek.ConfigError, match="already holds"):
        ek.fea.inverse(ek.load_platform("hou-6pss"), np.zeros((2, 6)), nlgeom=False, keep=keep, workers=2)
    # a new folder works, and a kept run holds the whole deck and its log
    fresh = tmp_path / "fresh"
    assert main(POSE + ["--linear", "--keep", str(fresh)]) == 0
    assert {"elastokin.inp", "elastokin.dat", "elastokin.log"} <= {p.name for p in fresh.iterdir()}
    assert (fresh / "elastokin.inp").read_text().rstrip().endswith("*END STEP")


@pytest.fixture
def tiny_tmpfs(tmp_path):
    mnt = tmp_path / "full"
    mnt.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root; the full-disk case is not exercised here")
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)], capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"mount -t tmpfs is not permitted here ({proc.stderr.strip()})")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=False)


@needs_ccx
def test_full_disk_in_the_work_folder(tiny_tmpfs, monkeypatch, capsys):
    """A 64 kB tmpfs as TMPDIR: the deck (≈ 58 kB) fits, the solver's output does not."""
    monkeypatch.setattr(tempfile, "tempdir", str(tiny_tmpfs))
    assert main(POSE + ["--linear"]) == 1
    line = _sentence(capsys.readouterr().err)
    assert "ran out of disk space during the CalculiX inverse analysis" in line
    assert "nothing was read from the partial output" in line
    assert list(tiny_tmpfs.iterdir()) == []  # the temporary work folder is removed
    # --keep on the full file system: the same sentence, the partial folder kept for inspection
    keep = tiny_tmpfs / "job"
    assert main(POSE + ["--linear", "--keep", str(keep)]) == 1
    assert "ran out of disk space" in _sentence(capsys.readouterr().err)


@needs_ccx
def test_a_failed_run_is_never_cached(tmp_path, monkeypatch, platform):
    """The report's FEA cache stores a batch only after the solver succeeded: a killed, missing or
    non-converged run leaves no entry (and no cache file), and a partial result cannot be stored."""
    from elastokin import reproduce as rp

    path = tmp_path / "fea_cache.json"
    fea = rp._FEA(platform, path, run_solver=True, use_cache=True, progress=lambda _: None)
    req = rp.FEARequest("probe", "probe column", "inverse", np.zeros((1, 6)), False)
    monkeypatch.setenv("PATH", str(tmp_path))  # no ccx
    with pytest.raises(ek.SolverError, match="not found on PATH"):
        fea.get(req)
    assert len(fea.cache) == 0 and not path.exists()
    cache = FEACache(path)
    with pytest.raises(ValueError, match="non-finite actuators"):
        cache.put("k", {"actuators": np.array([1.0, np.nan])}, solver_version="x", seconds_per_pose=1.0)
    assert cache.get("k") is None and len(cache) == 0
    # an entry of a partial run in a file (an older version could write one) is a miss
    path.write_text(
        '{"format": %d, "entries": {"k": {"computed_at": "t", "solver_version": "x", "seconds_per_pose": 1,'
        ' "results": {"actuators": [1.0, NaN]}}, "ok": {"computed_at": "t", "solver_version": "x",'
        ' "seconds_per_pose": 1, "results": {"actuators": [1.0, 2.0]}}}}' % CACHE_FORMAT
    )
    again = FEACache(path)
    assert len(again) == 2 and again.get("k") is None
    assert again.get("ok").results["actuators"].tolist() == [1.0, 2.0]
