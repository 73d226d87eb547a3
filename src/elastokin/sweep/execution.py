"""Running a sweep's chunks: in-process, on a local Dask cluster, or on an existing scheduler.

A chunk is a task on whole variants (or designs); its result depends only on its inputs and
the per-item seeds, so the order in which workers finish never changes a number.  Results
reach ``on_result(index, value)`` as they complete (any order); :class:`OrderedSink` turns
that into an in-order stream for the Parquet writer.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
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
    """How a sweep ran: ``engine`` is ``"dask.distributed"`` or ``"in-process"``; on a local
    cluster ``chunks_in_process`` chunks ran in this process while the cluster started."""

    engine: str
    workers: int
    elapsed_s: float
    chunks_in_process: int = 0


def run_chunks(
    func,
    chunks,
    *,
    cluster="local",
    scheduler=None,
    workers=None,
    warm=None,
    on_result,
    progress=False,
    compute_while_starting=True,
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
        (default one per core) of one thread each, started and closed here; while it starts,
        this process computes chunks from the front itself (the rest go to the workers as soon
        as they are up).  ``None``: in-process, one chunk after the other (tests, small runs).
        Ignored with ``scheduler``.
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
    compute_while_starting : bool
        With ``cluster="local"``: compute chunks here while the cluster starts.  ``False`` when a
        chunk's numbers could depend on where it runs (BLAS sums that follow the thread count,
        which Dask pins to one in its workers and this process may not).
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
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover - the sweep extra is missing
        raise ConfigError(
            "Dask sweeps need the 'sweep' extra: pip install 'elastokin[sweep]' (or run with cluster=None)"
        ) from exc
    if scheduler is None:
        return _run_local(func, chunks, workers, warm, on_result, report, start, compute_while_starting)
    try:
        client = Client(scheduler, timeout="10s")
    except OSError as exc:
        raise ConfigError(
            f"cannot reach the Dask scheduler at {scheduler!r} ({exc}); start it or check the address"
        ) from exc
    with client:
        if warm is not None:
            client.run(warm)
        n_workers = len(client.scheduler_info()["workers"])
        _collect(_submit(client, func, chunks, range(len(chunks))), on_result, report, 0)
    return Execution("dask.distributed", n_workers, time.perf_counter() - start)


def _submit(client, func, chunks, indices) -> dict:
    """Submit the chunks ``indices``: key -> (chunk index, future)."""
    futures = [client.submit(func, *chunks[k], pure=False) for k in indices]
    return {f.key: (k, f) for k, f in zip(indices, futures)}


def _collect(futures, on_result, report, done):
    """Hand each finished future's result on (``futures``: key -> (chunk index, future))."""
    from dask.distributed import as_completed

    for future in as_completed([f for _, f in futures.values()]):
        on_result(futures[future.key][0], future.result())
        future.release()
        done += 1
        report(done)


class _Front:
    """Chunk indices handed out from the front to this process until :meth:`close` gives the
    rest to the cluster (thread-safe: the cluster starts in another thread)."""

    def __init__(self, n):
        self._n, self._next, self._closed, self._lock = n, 0, False, threading.Lock()

    def take(self):
        with self._lock:
            if self._closed or self._next >= self._n:
                return None
            self._next += 1
            return self._next - 1

    def close(self) -> range:
        with self._lock:
            self._closed = True
            return range(self._next, self._n)


def _run_local(func, chunks, workers, warm, on_result, report, start, compute_while_starting) -> Execution:
    """A local cluster, started in a background thread; until it is up (forkserver, workers,
    warm-up) this process, whose kernels the sweep's nominal solve has already loaded, computes
    chunks from the front, so the cores do not idle while the workers start (issue 28)."""
    from dask.distributed import Client

    front = _Front(len(chunks))
    if not compute_while_starting:
        front.close()

    def connect():
        try:
            cluster = local_cluster(workers)
            try:
                client = Client(cluster)
                if warm is not None:
                    client.run(warm)
                return cluster, client, _submit(client, func, chunks, front.close())
            except BaseException:
                cluster.close()
                raise
        finally:
            front.close()  # whatever happened, this process takes no more chunks

    done = 0
    with ThreadPoolExecutor(1, thread_name_prefix="elastokin-cluster-start") as pool:
        started = pool.submit(connect)
        try:
            if warm is not None and compute_while_starting:
                warm()
            while (k := front.take()) is not None:
                on_result(k, func(*chunks[k]))
                done += 1
                report(done)
        except BaseException:
            front.close()
            try:
                cluster, client, _ = started.result()
                client.close()
                cluster.close()
            except Exception:  # noqa: BLE001 - the chunk's error is the one to raise
                pass
            raise
        cluster, client, futures = started.result()
    in_process = done
    try:
        with client:
            n_workers = len(client.scheduler_info()["workers"])
            _collect(futures, on_result, report, done)
    finally:
        cluster.close()
    return Execution("dask.distributed", n_workers, time.perf_counter() - start, chunks_in_process=in_process)


def local_cluster(workers=None):
    """A ``LocalCluster`` of ``workers`` one-thread worker processes (default one per core), with
    ``NUMBA_NUM_THREADS=1`` in each and Dask's housekeeping made rare (:data:`QUIET_DASK`; the
    workers inherit the configuration set while they start).  The workers are forked from a
    forkserver that has elastokin imported and the nonlinear kernels loaded (:func:`forkserver`),
    so they start in ≈ 0.1 s instead of importing and loading them each.  Close it (or use it in
    ``with``)."""
    import dask
    from dask.distributed import LocalCluster

    n = int(workers) if workers is not None else (os.cpu_count() or 1)
    method = "forkserver" if forkserver() else "spawn"
    with dask.config.set({**QUIET_DASK, "distributed.worker.multiprocessing-method": method}):
        return LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            env={"NUMBA_NUM_THREADS": "1"},
        )


#: Modules the forkserver imports: Dask's worker, and elastokin with its kernels loaded.
FORKSERVER_PRELOAD = ("distributed", "elastokin.sweep._forkserver")


def forkserver() -> bool:
    """Start, once per process, the multiprocessing forkserver that :func:`local_cluster` forks
    its workers from, with :data:`FORKSERVER_PRELOAD` imported (:mod:`elastokin.sweep._forkserver`
    loads the nonlinear kernels from their cache).  It is started with the environment a Dask
    nanny gives a spawned worker (``distributed.nanny.pre-spawn-environ``: one OpenMP/BLAS thread,
    malloc trimming) and ``NUMBA_NUM_THREADS=1``: a forked worker inherits the server's
    environment and its already loaded libraries, not the nanny's.  Returns at once when the
    server runs already (later clusters of this process start in ≈ 0.1 s).  False where the
    platform has no forkserver (Windows): the workers are then spawned, as Dask does by default."""
    import multiprocessing
    from multiprocessing import forkserver as mp_forkserver

    import dask
    import distributed  # noqa: F401 - registers the pre-spawn environment in dask.config

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(list(FORKSERVER_PRELOAD))
    env = {k: str(v) for k, v in dask.config.get("distributed.nanny.pre-spawn-environ").items() if v is not None}
    with _environ({**env, "NUMBA_NUM_THREADS": "1"}):
        mp_forkserver.ensure_running()
    return True


_ENVIRON_LOCK = threading.Lock()


@contextmanager
def _environ(values):
    with _ENVIRON_LOCK:
        saved = {k: os.environ.get(k) for k in values}
        os.environ.update(values)
        try:
            yield
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v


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
