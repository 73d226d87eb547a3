"""One expensive fixture per test session, also under pytest-xdist.

A module-scoped fixture runs once per worker that gets a test of its module, and
``--dist load`` (``make test``: ``-n auto``) spreads a module's tests over both workers: a
minute-long ``reproduce`` run, or an FEA reference, would be made twice.  :func:`shared_folder`
makes it once: the first worker to ask builds the folder under the session's common base
temporary directory while holding a file lock; the other waits for it, then reads the same
files.  :func:`shared_value` does the same for a picklable value (an FEA result); modules that
need the same reference share it by name.
"""

from __future__ import annotations

import fcntl
import os
import pickle
from pathlib import Path

#: Written last into a finished folder: one without it (a build that failed) is built again.
DONE = ".complete"


def shared_folder(tmp_path_factory, name: str, build) -> Path:
    """A folder that ``build(folder)`` fills once per test session (once in all xdist workers,
    and once for every module that asks for the same ``name``).

    The tests that use it must only read it.
    """
    base = tmp_path_factory.getbasetemp()
    # under xdist the workers' base temporary directories are popen-gwN inside the controller's
    # (one per session); without it the session's own
    folder = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / f"shared-{name}"
    with open(f"{folder}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if not (folder / DONE).is_file():
            folder.mkdir(exist_ok=True)
            build(folder)
            (folder / DONE).touch()
    return folder


def shared_value(tmp_path_factory, name: str, compute):
    """``compute()`` once per test session (see :func:`shared_folder`), each caller getting an
    unpickled copy of the same value."""
    folder = shared_folder(tmp_path_factory, name, lambda f: (f / "value.pickle").write_bytes(pickle.dumps(compute())))
    return pickle.loads((folder / "value.pickle").read_bytes())
