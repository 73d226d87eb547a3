"""Atomic outputs: every file elastokin writes appears whole or not at all.

A writer writes a temporary file in the destination's folder (same file system) and renames it
over the destination with :func:`os.replace` only when everything succeeded.  On any exception,
``KeyboardInterrupt`` and ``SystemExit`` included (the CLI turns ``SIGTERM`` into a
:class:`Terminated` and defers it and Ctrl-C while a temporary file is created, see
:func:`terminate_on_sigterm`), the temporary file is removed and the
old file, if there was one, is untouched.  A reader never sees a truncated file.

* :func:`atomic_write` — a file object to write text or bytes into;
* :func:`atomic_path` — a temporary *path* for writers that take a file name (``savefig``,
  ``pyarrow.parquet.ParquetWriter``, ``numpy.savez``); it ends in the destination's suffix;
* :func:`write_text` / :func:`write_bytes` / :func:`savefig` — the one-call forms.

Temporary names are ``.NAME.XXXXXXXX.tmpSUFFIX`` (hidden, next to the destination).
"""

from __future__ import annotations

import os
import signal
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .errors import ConfigError

__all__ = [
    "atomic_write",
    "atomic_path",
    "write_text",
    "write_bytes",
    "savefig",
    "temporary_files",
    "Terminated",
    "terminate_on_sigterm",
]


class Terminated(KeyboardInterrupt):
    """Raised in the main thread when the process receives ``SIGTERM`` (see :func:`terminate_on_sigterm`).

    A ``KeyboardInterrupt`` so that code which stops cleanly on Ctrl-C (``elastokin serve``)
    stops the same way on ``SIGTERM``.
    """


def _folder(path: Path) -> Path:
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ConfigError(f"cannot write {path}: folder {folder} does not exist; create it or choose another path")
    return folder


def _mode_bits() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


#: SIGTERM and SIGINT handling (see :func:`terminate_on_sigterm`): while ``_DEFER[0]`` > 0 the
#: handler only records the signal in ``_DEFER[1]``; the code that deferred it raises when it is safe.
_DEFER = [0, None]


def _interruption(signum) -> KeyboardInterrupt:
    """The exception a signal becomes: ``KeyboardInterrupt`` for SIGINT (Ctrl-C), :class:`Terminated` otherwise."""
    if signum == signal.SIGINT:
        return KeyboardInterrupt()
    return Terminated(f"terminated by signal {signum}")


def _defer():
    _DEFER[0] += 1


def _undefer() -> int | None:
    """End a deferral; the signal that arrived meanwhile (if any, once the last deferral ends)."""
    _DEFER[0] -= 1
    if _DEFER[0] == 0 and _DEFER[1] is not None:
        signum, _DEFER[1] = _DEFER[1], None
        return signum
    return None


class atomic_path:
    """A temporary path next to ``path``, renamed over it when the ``with`` block succeeds.

    Parameters
    ----------
    path : str or Path
        The destination.  Its folder must exist (ConfigError otherwise).

    The ``with`` target is the temporary :class:`~pathlib.Path`; it exists (empty) at the start
    of the block and is removed on any exception.  (A class, not a generator: ``SIGTERM``, which
    and Ctrl-C, which the handlers of :func:`terminate_on_sigterm` turn into an exception at any bytecode, cannot
    fall between creating the file and the start of the block.)
    """

    def __init__(self, path):
        self.path = Path(path)
        self.tmp = None

    def __enter__(self) -> Path:
        folder = _folder(self.path)
        _defer()
        try:
            try:
                name = None
                fd, name = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=f".tmp{self.path.suffix}", dir=folder)
                self.tmp = Path(name)
                os.close(fd)
            finally:
                signum = _undefer()
            if signum is not None:
                raise _interruption(signum)
        except BaseException:  # also a SIGTERM/SIGINT handled just after the deferral ended
            self._remove()
            raise
        return self.tmp

    def _remove(self):
        if self.tmp is not None:
            self.tmp.unlink(missing_ok=True)

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            self._remove()
            return False
        try:
            os.chmod(self.tmp, _mode_bits())
            os.replace(self.tmp, self.path)
        except BaseException:
            self._remove()
            raise
        return False


class atomic_write:
    """Open a temporary file next to ``path`` for writing; rename it over ``path`` on success.

    Parameters
    ----------
    path : str or Path
    mode : {"w", "wb"}
        Text or binary.
    encoding, newline :
        As for :func:`open` (text mode only).

    The ``with`` target is the open file object; on any exception in the block the temporary
    file is removed and ``path`` is untouched.
    """

    def __init__(self, path, mode: str = "w", *, encoding: str | None = "utf-8", newline: str | None = None):
        if mode not in ("w", "wb"):
            raise ValueError(f"atomic_write mode must be 'w' or 'wb', got {mode!r}")
        self._target = atomic_path(path)
        self._mode, self._encoding, self._newline = mode, encoding, newline
        self._fh = None

    def __enter__(self):
        _defer()
        try:
            try:
                tmp = self._target.__enter__()
                if self._mode == "wb":
                    self._fh = open(tmp, "wb")
                else:
                    self._fh = open(tmp, "w", encoding=self._encoding, newline=self._newline)
            finally:
                signum = _undefer()
            if signum is not None:
                raise _interruption(signum)
        except BaseException:
            if self._fh is not None:
                self._fh.close()
            self._target._remove()
            raise
        return self._fh

    def __exit__(self, exc_type, exc, tb):
        try:
            if exc_type is None:
                self._fh.flush()
                os.fsync(self._fh.fileno())
            self._fh.close()
        except BaseException:
            self._target.__exit__(*sys.exc_info())
            raise
        return self._target.__exit__(exc_type, exc, tb)


def write_text(path, text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_write(path, "w", encoding=encoding, newline="") as fh:
        fh.write(text)
    return Path(path)


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_write(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def temporary_files(folder) -> list[Path]:
    """Temporary files of :func:`atomic_path` left in ``folder`` (none, unless a process was killed
    with ``SIGKILL`` mid-write)."""
    return sorted(p for p in Path(folder).glob(".*.tmp*") if p.is_file())


@contextmanager
def terminate_on_sigterm():
    """Within the block, ``SIGTERM`` raises :class:`Terminated` and ``SIGINT`` (Ctrl-C)
    ``KeyboardInterrupt`` in the main thread (so every ``finally`` and atomic writer cleans up);
    both are deferred while :class:`atomic_path` / :class:`atomic_write` create their temporary
    file (raised, the file removed, when that ends).  The previous handlers are restored afterwards.

    SIGINT is handled only where Python's own Ctrl-C handler is installed (not where it is
    ignored, e.g. a background job).  Outside the main thread (where handlers cannot be
    installed) the block runs unchanged.
    """

    def handler(signum, frame):
        if _DEFER[0] > 0:  # inside a critical section of atomic_path: raised when it ends
            _DEFER[1] = signum
            return
        raise _interruption(signum)

    try:
        previous = {signal.SIGTERM: signal.signal(signal.SIGTERM, handler)}
    except ValueError:  # not the main thread
        yield
        return
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)


def savefig(fig, path, **kwargs) -> Path:
    """``fig.savefig`` to ``path`` atomically; the format from its suffix (default ``png``)."""
    path = Path(path)
    fmt = kwargs.pop("format", None) or (path.suffix[1:].lower() if path.suffix else "png")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, **kwargs)
    return path
