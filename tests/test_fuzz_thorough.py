"""The fuzz tests under the thorough Hypothesis profile (12× the quick profile's examples,
14 400 generated in all, random): a pytest run of them with ELASTOKIN_HYPOTHESIS_PROFILE=thorough."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from .fuzz_support import PROFILE_ENV

ROOT = Path(__file__).resolve().parents[1]
FILES = ["tests/test_fuzz_cli.py", "tests/test_fuzz_inputs.py"]


@pytest.mark.slow
def test_fuzz_thorough_profile():
    env = {**os.environ, PROFILE_ENV: "thorough", "PYTHONPATH": str(ROOT / "src")}
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "not slow", *FILES]
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-6000:] + proc.stderr[-2000:]
