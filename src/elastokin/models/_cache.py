"""numba's on-disk cache of the model kernels: stale entries cleared.

numba keys a cached kernel on its own source file only: after an edit to a kernel it *calls*
in another module (``_rod.py``, ``_kernels.py``, …) it would load the stale machine code.  So
the kernels' cache is keyed on the source of every kernel module together:
:func:`clear_stale` (run when :mod:`elastokin.models.nonlinear` is imported, before any kernel
is loaded) hashes every ``models/**/*.py`` that defines a kernel (mentions ``njit``, ``cfunc`` or ``intrinsic``) and
``_status.py`` and ``nonlinear/state.py`` (their constants are compiled into the kernels),
and, when the hash differs from the one stored beside the cache files, deletes those files
(the next call compiles afresh).
Pure-Python modules (``model.py``, ``base.py``, …) are not part of the key.  :func:`._warm.warm`
compiles every kernel the CLI and the library use (``make setup`` runs it: target ``kernels``).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: File beside the cache files holding the source hash they were compiled from.
KEY_FILE = "elastokin-kernels.key"


#: Modules without a kernel whose constants the kernels read (compiled in as constants): the
#: status codes, and the workspace layout and its flag slots (``nonlinear/state.py``).
KERNEL_CONSTANTS = ("_status.py", "state.py")
#: A module defines compiled code when it mentions one of these (``@intrinsic``: code compiled
#: into its callers, ``_entry.integrate_chains``; ``cfunc``: the integrator's entry point).
KERNEL_WORDS = (b"njit", b"intrinsic", b"cfunc")


def kernel_sources() -> list[Path]:
    """The ``models`` files the compiled kernels depend on (see the module docstring)."""
    return [
        path
        for path in sorted(HERE.rglob("*.py"))
        if path.name in KERNEL_CONSTANTS or any(word in path.read_bytes() for word in KERNEL_WORDS)
    ]


def source_key() -> str:
    """SHA-256 (hex, 16 digits) of :func:`kernel_sources`."""
    h = hashlib.sha256()
    for path in kernel_sources():
        h.update(path.relative_to(HERE).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dirs(dispatchers) -> set[Path]:
    """Where numba keeps the cache of these ``@njit(cache=True)`` functions."""
    return {Path(d._cache._cache_path) for d in dispatchers}


def clear_stale(dispatchers) -> int:
    """Delete the cache files in the dispatchers' cache folders when the models' source changed.

    Returns the number of files deleted.  A folder that cannot be written is left alone
    (numba then falls back to compiling without a cache).
    """
    key = source_key()
    removed = 0
    for folder in cache_dirs(dispatchers):
        stamp = folder / KEY_FILE
        try:
            if stamp.is_file() and stamp.read_text().strip() == key:
                continue
            for path in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
                path.unlink(missing_ok=True)
                removed += 1
            folder.mkdir(parents=True, exist_ok=True)
            tmp = folder / f"{KEY_FILE}.{os.getpid()}"
            tmp.write_text(key + "\n")
            tmp.replace(stamp)
        except OSError:
            continue
    return removed


def compile_pending(dispatchers) -> bool:
    """Whether the first call of one of these ``@njit(cache=True)`` kernels compiles: none of its
    signatures compiled in this process, and no index of it in numba's on-disk cache."""
    return any(not d.overloads and not Path(d._cache._cache_file._index_path).exists() for d in dispatchers)
