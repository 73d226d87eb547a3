"""Run an external solver in a work directory: subprocess, timeout, captured output.

The runner knows nothing about decks: it writes the files it is given, runs one
command, and hands back what the process printed.  Failures become
:class:`~elastokin.errors.SolverError` with the relevant output quoted.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ..errors import SolverError

#: Lines of solver output quoted in an error message.
QUOTED_LINES = 25


@dataclass(frozen=True)
class RunOutput:
    """What one solver run produced.

    Attributes
    ----------
    command : tuple of str
    returncode : int
    stdout, stderr : str
    wall_time : float
        s.
    workdir : Path
        Where it ran (may be deleted after the caller's ``with`` block).
    """

    command: tuple
    returncode: int
    stdout: str
    stderr: str
    wall_time: float
    workdir: Path


def single_thread_env() -> dict:
    """The environment with every thread pool set to one (the machine is shared)."""
    env = dict(os.environ)
    for key in (
        "OMP_NUM_THREADS",
        "OPENBLAS_NUM_THREADS",
        "MKL_NUM_THREADS",
        "CCX_NPROC_STIFFNESS",
        "CCX_NPROC_EQUATION_SOLVER",
        "CCX_NPROC_RESULTS",
        "NUMBA_NUM_THREADS",
    ):
        env[key] = "1"
    return env


@contextmanager
def workdir(keep: str | os.PathLike | None = None):
    """A work directory: ``keep`` (created, kept) or a temporary one (deleted afterwards)."""
    if keep is not None:
        path = Path(keep)
        path.mkdir(parents=True, exist_ok=True)
        yield path
    else:
        with tempfile.TemporaryDirectory(prefix="elastokin-fea-") as tmp:
            yield Path(tmp)


def find_executable(name: str, hint: str) -> str:
    """Absolute path of ``name`` on PATH, or SolverError with an install hint."""
    path = shutil.which(name)
    if path is None:
        raise SolverError(f"solver executable {name!r} not found on PATH ({os.environ.get('PATH', '')}); {hint}")
    return path


def tail(text: str, n: int = QUOTED_LINES) -> str:
    lines = [line for line in text.splitlines() if line.strip()]
    return "\n".join(lines[-n:])


def run(command, cwd: Path, timeout: float, files: dict | None = None, env: dict | None = None) -> RunOutput:
    """Write ``files`` into ``cwd`` and run ``command`` there.

    Parameters
    ----------
    command : sequence of str
    cwd : Path
    timeout : float
        s; a run that takes longer is killed and raises SolverError.
    files : dict of str -> str, optional
        File name → text, written before the run.
    env : dict, optional
        Default: :func:`single_thread_env`.

    Returns
    -------
    RunOutput
        Also for a non-zero exit code (the caller decides what failed).

    Raises
    ------
    SolverError
        The executable could not be started, or the timeout passed.
    """
    cwd = Path(cwd)
    for name, text in (files or {}).items():
        (cwd / name).write_text(text)
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            list(command),
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=timeout,
            env=env if env is not None else single_thread_env(),
        )
    except FileNotFoundError as exc:
        raise SolverError(f"could not start {command[0]!r}: {exc}") from None
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        raise SolverError(
            f"{Path(command[0]).name} did not finish within {timeout:g} s (raise timeout=); last output:\n{tail(out)}"
        ) from None
    return RunOutput(tuple(command), proc.returncode, proc.stdout, proc.stderr, time.perf_counter() - t0, cwd)


def python_command(module: str, *args: str) -> list:
    """Command running ``python -m module args`` with this interpreter."""
    return [sys.executable, "-m", module, *args]
