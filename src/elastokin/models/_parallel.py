"""Batches on every core: fixed chunks of a batch run on threads (the kernels release the GIL).

The chunks depend only on the batch size and the chunk size, never on the number of threads,
so a result is the same bits on one thread or many.  The thread count is numba's:
``NUMBA_NUM_THREADS`` (default: the CPU count).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numba


def thread_count() -> int:
    """Threads for batches: ``NUMBA_NUM_THREADS`` (numba's default: the CPU count)."""
    return max(1, int(numba.config.NUMBA_NUM_THREADS))


def run_chunks(kernel, n: int, chunk: int, threads: int | None = None) -> None:
    """Call ``kernel(lo, hi)`` for the chunks ``[lo, hi)`` of ``[0, n)``, on up to ``threads`` threads.

    ``kernel`` must release the GIL (``@njit(nogil=True)``) for the threads to run in parallel
    and must write only its own chunk.  One chunk, or one thread, runs in the calling thread.
    """
    bounds = [(lo, min(lo + chunk, n)) for lo in range(0, n, chunk)]
    threads = min(thread_count() if threads is None else int(threads), len(bounds))
    if threads <= 1:
        for lo, hi in bounds:
            kernel(lo, hi)
        return
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for future in [pool.submit(kernel, lo, hi) for lo, hi in bounds]:
            future.result()
