"""Running a sweep's chunks: in-process, on a local Dask cluster, or on an existing scheduler.

A chunk is a task on whole variants (or designs); its result depends only on its inputs and
the per-item seeds, so the order in which workers finish never changes a number.  Results
reach ``on_result(index, value)`` as they complete (any order); :class:`OrderedSink` turns
that into an in-order stream for the Parquet writer.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

from ..errors import ConfigError
from ..resources import MAX_WORKERS, WORKER_COST, require_within

CLUSTERS = ("local", None)

# Dask's housekeeping on a cluster of compute-bound one-thread workers, made rare.  By default
# every server (scheduler, nannies, workers) measures its event-loop tick every 20 ms, samples
# system metrics every 500 ms and worker memory every 100 ms, and each worker's statistical
# profiler walks the computing thread's stack every 10 ms.  Measured on this project's 2-core
# machine (issue 16): an idle 2-worker LocalCluster burns 0.15 of a core with the defaults and
# 0.015 with these values, and a tolerance sweep's total CPU falls from 1.22x to 1.0x the
# in-process CPU.  Nothing here changes what is computed; only the dashboard's profiles and
# monitoring get coarser, and the nanny checks the memory limit every second.
QUIET_DASK = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}


def check_workers(workers, max_workers=MAX_WORKERS):
    """Refuse a local cluster of ``workers`` processes that is not a positive integer or is over
    ``max_workers`` (0 or None: no ceiling) before anything starts; ``None`` (one per core) passes.

    Raises
    ------
    ConfigError
        Not a positive integer.
    ResourceLimitError
        Over the ceiling (its message estimates the memory and start-up time).
    """
    if workers is None:
        return
    try:
        n = int(workers)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(f"workers must be a positive integer, got {workers!r}") from None
    if n < 1 or n != workers:
        raise ConfigError(f"workers must be a positive integer (>= 1), got {workers!r}")
    require_within(
        "local Dask workers",
        n,
        max_workers,
        keyword="max_workers",
        flag="--max-workers",
        bytes_each=WORKER_COST[0],
        seconds_each=WORKER_COST[1],
        detail="one process each",
        fix=f"give fewer --workers (this machine has {os.cpu_count() or 1} cores)",
    )


@dataclass(frozen=True)
class Execution:
    """How a sweep ran: ``engine`` is ``"dask.distributed"`` or ``"in-process"``."""

    engine: str
    workers: int
    elapsed_s: float


def run_chunks(
    func, chunks, *, cluster="local", scheduler=None, workers=None, warm=None, on_result, progress=False
) -> Execution:
    """Evaluate ``func(*chunk)`` for every chunk and hand each result to ``on_result``.

    Parameters
    ----------
    func : callable
        A module-level function (picklable), pure in its arguments.
    chunks : list of tuple
        Positional arguments of each call.
    cluster : {"local", None}
        ``"local"``: a ``dask.distributed.LocalCluster`` with ``workers`` worker processes
        (default one per core) of one thread each, started and closed here.  ``None``:
        in-process, one chunk after the other (tests, small runs).  Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a running Dask scheduler, e.g. ``"tcp://host:8786"``.
    workers : int, optional
        Workers of the local cluster.
    warm : callable, optional
        Run once on every worker before the chunks (e.g. to load the numba kernels).
    on_result : callable
        ``on_result(index, value)`` for each chunk, in completion order.
    progress : bool or callable
        ``True``: a progress bar on stderr; a callable gets ``(done, total)`` after each chunk.
    """
    if cluster not in CLUSTERS:
        raise ConfigError(f"cluster must be 'local' or None (in-process), got {cluster!r}")
    check_workers(workers, max_workers=None)
    report = _progress(progress, len(chunks))
    start = time.perf_counter()
    if scheduler is None and cluster is None:
        if warm is not None:
            warm()
        for k, chunk in enumerate(chunks):
            on_result(k, func(*chunk))
            report(k + 1)
        return Execution("in-process", 1, time.perf_counter() - start)

    try:
        from dask.distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - the sweep extra is missing
        raise ConfigError(
            "Dask sweeps need the 'sweep' extra: pip install 'elastokin[sweep]' (or run with cluster=None)"
        ) from exc
    local = None
    try:
        if scheduler is not None:
            try:
                client = Client(scheduler, timeout="10s")
            except OSError as exc:
                raise ConfigError(
                    f"cannot reach the Dask scheduler at {scheduler!r} ({exc}); start it or check the address"
                ) from exc
        else:
            local = local_cluster(workers)
            client = Client(local)
        with client:
            if warm is not None:
                client.run(warm)
            n_workers = len(client.scheduler_info()["workers"])
            futures = [client.submit(func, *chunk, pure=False) for chunk in chunks]
            index = {f.key: k for k, f in enumerate(futures)}
            for done, future in enumerate(as_completed(futures), start=1):
                on_result(index[future.key], future.result())
                future.release()
                report(done)
    finally:
        if local is not None:
            local.close()
    return Execution("dask.distributed", n_workers, time.perf_counter() - start)


def local_cluster(workers=None):
    """A ``LocalCluster`` of ``workers`` one-thread worker processes (default one per core), with
    ``NUMBA_NUM_THREADS=1`` in each and Dask's housekeeping made rare (:data:`QUIET_DASK`; the
    workers inherit the configuration set while they start).  Close it (or use it in ``with``)."""
    import dask
    from dask.distributed import LocalCluster

    n = int(workers) if workers is not None else (os.cpu_count() or 1)
    with dask.config.set(QUIET_DASK):
        return LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            env={"NUMBA_NUM_THREADS": "1"},
        )


class OrderedSink:
    """Pass results on in chunk order although they arrive in any order."""

    def __init__(self, write):
        self._write = write
        self._pending = {}
        self._next = 0

    def __call__(self, index, value):
        self._pending[index] = value
        while self._next in self._pending:
            self._write(self._pending.pop(self._next))
            self._next += 1


def _progress(progress, total):
    if callable(progress):
        return lambda done: progress(done, total)
    if not progress:
        return lambda done: None

    def bar(done):
        filled = int(30 * done / max(total, 1))
        end = "\n" if done == total else ""
        print(
            f"\rsweep [{'#' * filled}{'.' * (30 - filled)}] {done}/{total} chunks", end=end, file=sys.stderr, flush=True
        )

    return bar
