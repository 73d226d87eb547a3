"""Shared pieces of the property-based (Hypothesis) tests: profiles, the in-process CLI runner and
the error-contract property every run must satisfy.

Profiles (``settings.register_profile``), chosen by the environment variable
``ELASTOKIN_HYPOTHESIS_PROFILE``:

* ``quick`` (default): the default suite, ≈ 10³ examples over all the fuzz tests, derandomized
  (the same examples on every run, so the default suite is deterministic — with every elastokin
  module imported first, see :data:`ELASTOKIN_MODULES`);
* ``thorough``: ``THOROUGH_FACTOR`` × as many examples, random (a new sample each run);
  ``tests/test_fuzz_thorough.py`` (marked ``slow``) runs the fuzz tests under it.

Each test states its quick example count with :func:`examples`, which scales it for the profile.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import math
import os
import pkgutil
import re
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

import elastokin
from elastokin.cli import main

PROFILE_ENV = "ELASTOKIN_HYPOTHESIS_PROFILE"
THOROUGH_FACTOR = 12
_COMMON = dict(
    deadline=None,  # timings on a shared machine are not the property (benchmarks measure speed)
    database=None,  # no .hypothesis/ folder in the tree; failures print their @example
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large],
    print_blob=True,
)
settings.register_profile("quick", derandomize=True, **_COMMON)
settings.register_profile("thorough", derandomize=False, **_COMMON)
PROFILE = os.environ.get(PROFILE_ENV, "quick")
if PROFILE not in ("quick", "thorough"):
    raise RuntimeError(f"{PROFILE_ENV}={PROFILE!r}: use 'quick' or 'thorough'")
settings.load_profile(PROFILE)

#: Every elastokin module, imported before the first draw.  Hypothesis mixes the literal constants
#: of the project's imported modules into what it draws, so a derandomized test drew other examples
#: depending on what earlier tests (or this xdist worker's share of them) had imported: after
#: tests/test_calibration.py, test_calibrate_plan drew 244-pose plans (minutes) instead of refusals.
ELASTOKIN_MODULES = [
    importlib.import_module(m.name)
    for m in pkgutil.walk_packages(elastokin.__path__, "elastokin.")
    if not m.name.endswith("__main__")
]


def examples(quick: int) -> int:
    """Example count of a test under the loaded profile (``quick`` in the quick profile)."""
    return quick * (THOROUGH_FACTOR if PROFILE == "thorough" else 1)


# -- strategies --------------------------------------------------------------------------------
#: Floats of every magnitude and the non-finite ones.
any_float = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-20, 20),  # the interesting range of this platform (stroke ±12 mm)
    st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e300, -1e300, 1.7976931348623157e308]),
)


def _formats(x: float) -> st.SearchStrategy[str]:
    forms = [repr(x), f"{x:g}", f"{x:.17e}", f"{x:E}"]
    if math.isfinite(x) and abs(x) < 1e15:
        forms.append(f"{x:f}")
    return st.sampled_from(forms)


#: A command-line token for a number: a float in some spelling, or not a number at all.
number_token = st.one_of(
    any_float.flatmap(_formats),
    st.sampled_from(["nan", "-nan", "inf", "-inf", "Infinity", "1e400", "-1e400", "0x10", "1_0", " 3", "", "1,5"]),
    st.integers(-(10**30), 10**30).map(str),
    st.text(st.characters(blacklist_categories=("Cs",)), max_size=8),
)
#: A token for an integer flag.
int_token = st.one_of(
    st.integers(-(10**12), 10**12).map(str),
    st.integers(-3, 300).map(str),
    st.sampled_from(["1e3", "2.5", "nan", "", "0", "-1", "99999999999999999999"]),
    st.text(max_size=5),
)


# -- the CLI, in process --------------------------------------------------------------------------
@dataclass
class Run:
    argv: list
    code: int
    out: str
    err: str
    warned: list
    new_files: set


def run_cli(argv, cwd: Path) -> Run:
    """``elastokin.cli.main(argv)`` in ``cwd`` with stdout/stderr captured; SystemExit → its code.

    Any exception other than SystemExit propagates: a traceback is a failed property.
    """
    before = set(_tree(cwd))
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        os.chdir(cwd)
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = main([str(a) for a in argv])
                except SystemExit as exc:  # argparse: 2 for usage errors, 0 for --help
                    code = exc.code if isinstance(exc.code, int) else 1
        finally:
            os.chdir(old)
    new = set(_tree(cwd)) - before
    return Run(list(argv), code, out.getvalue(), err.getvalue(), [str(w.message) for w in caught], new)


def _tree(root: Path):
    return [str(p.relative_to(root)) for p in Path(root).rglob("*")]


@contextlib.contextmanager
def workdir():
    with tempfile.TemporaryDirectory(prefix="ek-fuzz-") as d:
        yield Path(d)


_NONFINITE = re.compile(r"(?<![A-Za-z_])(nan|inf|infinity)(?![A-Za-z_])", re.IGNORECASE)
#: argparse's own usage error: usage lines, then "elastokin SUB: error: ..." on one line.
_ARGPARSE_ERROR = re.compile(r"^elastokin(?: [\w-]+)*: error: \S.*$")
_OUR_ERROR = re.compile(r"^elastokin: error: \S.*$")


def assert_contract(run: Run, keep_on_failure=()):
    """The error contract of every CLI run.

    * exit code in {0, 1, 2, 3};
    * no traceback, and no warning (a subprocess would print it to stderr);
    * non-zero: stderr is one error sentence — ``elastokin: error: ...`` on one line (a limit
      check may follow it with an indented list of the violations), or argparse's usage lines
      followed by its one-line ``error:``;
    * zero: every number printed on stdout is finite (no nan/inf token);
    * non-zero: no new file at all in the working folder (no output, no temporary left
      behind), except those named in ``keep_on_failure``.
    """
    ctx = f"argv={run.argv!r}\nexit={run.code}\nstdout={run.out[-2000:]!r}\nstderr={run.err[-2000:]!r}"
    assert run.code in (0, 1, 2, 3), ctx
    assert "Traceback" not in run.err and "Traceback" not in run.out, ctx
    assert not run.warned, f"warnings {run.warned}\n{ctx}"
    if run.code == 0:
        bad = _NONFINITE.search(run.out)
        assert bad is None, f"non-finite number {bad.group(0)!r} printed on success\n{ctx}"
        return
    lines = run.err.rstrip("\n").split("\n")
    if _OUR_ERROR.match(lines[0]):
        assert all(line.startswith("  ") for line in lines[1:]), f"stderr is not one error sentence\n{ctx}"
    else:
        assert _ARGPARSE_ERROR.match(lines[-1]) and lines[0].startswith("usage:"), f"stderr not one error\n{ctx}"
        assert run.code == 2, ctx
    left = run.new_files - {str(k) for k in keep_on_failure}
    assert not left, f"files left behind on failure: {sorted(left)}\n{ctx}"
