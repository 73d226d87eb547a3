"""The loud references (tests/references.py): with ``ELASTOKIN_REQUIRE_REFERENCES=1`` a missing
reference code stops the run before its first test and names itself; without it the run goes on.

A reference is made missing for real in a child pytest: a module by a package of the same name
earlier on ``sys.path`` whose import fails (as an absent one's does), a program by a ``PATH``
without it.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from . import references

ROOT = Path(__file__).resolve().parents[1]


def _pytest(tmp_path, require: bool):
    shadow = tmp_path / "shadow" / "exudyn"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text("raise ImportError('exudyn hidden by tests/test_references.py')\n")
    env = dict(os.environ, PATH="", PYTHONPATH=os.pathsep.join([str(shadow.parent), *sys.path]))
    env[references.REQUIRE_ENV] = "1" if require else "0"
    argv = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", "tests/test_status.py"]
    return subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)


def test_a_missing_required_reference_stops_the_run_and_names_it(tmp_path):
    proc = _pytest(tmp_path, require=True)
    assert proc.returncode == pytest.ExitCode.USAGE_ERROR, proc.stdout + proc.stderr
    out = proc.stdout + proc.stderr
    assert "these test references are missing" in out
    for name, install in (
        ("exudyn", ".[exudyn]"),
        ("chromium", "apt-get install chromium"),
        ("calculix", "calculix-ccx"),
    ):
        assert name in out and install in out
    assert "pipython" not in out.split("missing:")[1]  # present references are not named
    assert " passed" not in out  # stopped before the first test


def test_without_the_requirement_the_run_goes_on(tmp_path):
    proc = _pytest(tmp_path, require=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert " passed" in proc.stdout


def test_need_skips_or_fails(monkeypatch):
    """In a test: a missing reference skips, or fails when required."""
    monkeypatch.setitem(
        references.REFERENCES,
        "nothing",
        references.Reference("nothing", "a test", "none", program="no-such-program-here"),
    )
    monkeypatch.setenv(references.REQUIRE_ENV, "0")
    with pytest.raises(pytest.skip.Exception, match="no-such|nothing is not installed"):
        references.need("nothing")
    monkeypatch.setenv(references.REQUIRE_ENV, "1")
    with pytest.raises(pytest.fail.Exception, match="ELASTOKIN_REQUIRE_REFERENCES=1: nothing is not installed"):
        references.need("nothing")
    assert references.need("pipython").__name__ == "pipython"
