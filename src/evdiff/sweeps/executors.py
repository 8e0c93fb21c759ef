"""Where the chunks of a sweep run: in this process, in local worker processes, or on a
Dask distributed cluster.

An executor runs ``fn(*args)`` tasks and hands back results as they complete::

    with ProcessExecutor(workers=2) as ex:
        for key, result in ex.run_tasks(fn, {key: args, ...}):
            ...

Each task of a sweep is a *chunk* of runs (:func:`evdiff.sweeps.runner.run_chunk`), so
the per-task cost (pickling, scheduling, a Parquet write in the parent) is paid once per
chunk, not once per run. A task that raises is yielded with its exception as the result;
a task lost with its worker (the process died: a crash, os._exit, the out-of-memory
killer) is yielded with a :class:`WorkerLost`, and the executor goes on with new
workers. ``tasks`` may be a mapping or an iterable of ``(key, args)`` pairs, read lazily:
only about two tasks per worker are in flight at a time.

Workers never outlive the sweep: a :class:`ProcessExecutor` worker runs a watchdog
thread that ends it within about half a second once the sweep's process is gone (even
killed with SIGKILL), and the forkserver asks Linux to end it with its parent
(``prctl(PR_SET_PDEATHSIG)``, see ``evdiff.sweeps._preload``).

- :class:`SerialExecutor`: this process, one chunk after another (debugging, tiny sweeps).
- :class:`ProcessExecutor`: a ``concurrent.futures.ProcessPoolExecutor``. Workers are
  forked from a *forkserver* that has already imported evdiff and loaded the compiled
  closed loop (``evdiff.sweeps._preload``), so a new pool starts its first run at full
  speed; the forkserver is started once per Python process and reused by later pools.
- :class:`DaskExecutor`: a ``distributed.Client`` on an existing scheduler (``address``)
  or on a ``LocalCluster`` it starts on 127.0.0.1 (``workers`` processes, one thread
  each, no dashboard). Workers must have evdiff installed; they warm up once when the
  executor starts.

Executors are reusable context managers: enter once, run several sweeps.

From a script, start a sweep under ``if __name__ == "__main__":``: worker processes
(forkserver, spawn, or a Dask LocalCluster's) import the main module, as with any use of
``multiprocessing``. The ``evdiff`` command line and notebooks need nothing.
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

WATCHDOG_PERIOD_S = 0.5  # chosen: how soon an orphaned worker notices (a syscall or two each time)
DEFAULT_DASK_TIMEOUT_S = 10.0  # chosen: a reachable scheduler answers in well under a second


class WorkerLost(RuntimeError):
    """A task did not come back because the worker process running it died."""


def _task_items(tasks):
    return iter(tasks.items()) if isinstance(tasks, dict) else iter(tasks)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie (a killed parent not yet reaped)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - exists, another user's (the pid was reused)
        return False
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:  # no /proc (not Linux): kill(0) decided
        return True


def _watch_parent(sweep_pid: int, parent_pid: int) -> None:
    while True:
        time.sleep(WATCHDOG_PERIOD_S)
        if os.getppid() != parent_pid or not _alive(sweep_pid):
            os._exit(1)


def one_blas_thread() -> None:
    """Limit this process's BLAS (and OpenMP) libraries to one thread (threadpoolctl).

    Why. The metrics reduce a run's log with ``@`` (numpy's dot, i.e. BLAS ddot), and the
    OpenBLAS bundled with numpy splits a dot of more than 10 000 elements (a run longer than
    10 s at 1 kHz) over every core, then keeps its threads spinning. In a pool of one worker
    per core each worker's threads fought the other workers for the cores: measured
    2026-12-15 on 2 cores, the benchmark's 480 runs of 15 s made 17.6-33 runs/s on 2
    workers against 48.6-56 on one, and a lone process used 1.98 cores for 55.5 runs/s
    where one BLAS thread gives 58.2 on one core. A pool's parallelism is its processes;
    Dask's own workers start with one BLAS thread for the same reason. Called in each
    worker of :class:`ProcessExecutor` and in the ``evdiff`` command's process; a Python
    caller's own process keeps its BLAS as it is."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def _worker_init(sweep_pid: int) -> None:
    """Initializer of every process-pool worker: one BLAS thread (:func:`one_blas_thread`),
    and a daemon thread that ends the worker when the sweep's process (or the worker's
    parent, the forkserver) is gone."""
    one_blas_thread()
    threading.Thread(target=_watch_parent, args=(sweep_pid, os.getppid()), daemon=True,
                     name="evdiff-parent-watchdog").start()


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class Executor:
    """Base class: a context manager with ``run_tasks``."""

    name = "executor"
    workers = 1

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def start(self) -> None:
        pass

    def close(self) -> None:
        pass

    def run_tasks(self, fn, tasks: dict):
        """Yield ``(key, result_or_exception)`` as the tasks ``fn(*tasks[key])`` finish."""
        raise NotImplementedError

    def describe(self) -> str:
        return f"{self.name} ({self.workers} worker{'s' if self.workers != 1 else ''})"


class SerialExecutor(Executor):
    name = "serial"

    def run_tasks(self, fn, tasks):
        for key, args in _task_items(tasks):
            try:
                res = fn(*args)
            except Exception as exc:  # noqa: BLE001
                res = exc
            yield key, res


def _mp_context(method: str | None):
    methods = multiprocessing.get_all_start_methods()
    if method is None:
        method = "forkserver" if "forkserver" in methods else "spawn"
    ctx = multiprocessing.get_context(method)
    if method == "forkserver":
        # no-op if this process's forkserver already runs (it keeps its first preload)
        ctx.set_forkserver_preload(["evdiff.sweeps._preload"])
    return ctx


class ProcessExecutor(Executor):
    """Local worker processes (``workers`` default: the CPUs this process may use).

    ``start_method``: 'forkserver' (default where available), 'spawn' or 'fork'.
    """

    name = "processes"

    def __init__(self, workers: int | None = None, start_method: str | None = None):
        self.workers = int(workers) if workers else default_workers()
        if self.workers < 1:
            raise ValueError("workers must be >= 1")
        self.start_method = start_method
        self._pool: ProcessPoolExecutor | None = None

    def start(self):
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=_mp_context(self.start_method),
                                             initializer=_worker_init, initargs=(os.getpid(),))

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def warm(self) -> None:
        """Start every worker and have it load the compiled code (blocks until done)."""
        from evdiff.sweeps.runner import warm_up

        self.start()
        futs = [self._pool.submit(warm_up) for _ in range(self.workers)]
        for f in futs:
            f.result()

    def run_tasks(self, fn, tasks):
        from concurrent.futures.process import BrokenProcessPool

        self.start()
        items = _task_items(tasks)
        pending: dict = {}

        def fill():
            for key, args in itertools.islice(items, max(0, 2 * self.workers - len(pending))):
                pending[self._pool.submit(fn, *args)] = key

        fill()
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                broken = False
                for f in done:
                    key = pending.pop(f)
                    exc = f.exception()
                    if isinstance(exc, BrokenProcessPool):
                        broken = True
                        exc = WorkerLost(f"a worker process died while this task was in flight ({exc})")
                    yield key, (exc if exc is not None else f.result())
                if broken:  # every task in flight is lost with the pool: report them, go on with new workers
                    for f in list(pending):
                        yield pending.pop(f), WorkerLost("a worker process died while this task was in flight")
                    self.close()
                    self.start()
                fill()
        finally:
            for f in pending:
                f.cancel()
            if pending:  # interrupted: do not leave the remaining chunks running
                self.close()


# What evdiff's own LocalCluster changes in Dask's defaults. Dask's nannies start workers
# with MALLOC_TRIM_THRESHOLD_=65536 (against fragmentation in long-lived pandas workers);
# setting it also fixes glibc's mmap threshold, so the ~7 MB log of every 15 s run is a
# fresh mmap, ~1800 page faults, each time: the runs took ~6-10 % longer than in a local
# process pool. ``None`` unsets the variable (Dask's documented way to drop an entry). A
# cluster at --scheduler keeps its own configuration.
# allowed-failures 0 (Dask: 3): on one machine a worker that dies running a task was killed
# by that task (a crash, os._exit, memory), so running it again only kills more workers; the
# sweep itself retries the runs of a lost chunk one by one (see evdiff.sweeps.sweep).
LOCAL_CLUSTER_CONFIG = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                        "distributed.scheduler.allowed-failures": 0}


def local_cluster(n_workers: int):
    """A ``distributed.LocalCluster`` of ``n_workers`` processes with one thread each, on
    127.0.0.1 only, without the dashboard, and with glibc's default memory trimming
    (:data:`LOCAL_CLUSTER_CONFIG`). (The scheduler's small HTTP server, which it starts
    even without a dashboard, goes to a free loopback port instead of 8787, so several
    clusters can run side by side.)"""
    import dask
    from distributed import LocalCluster

    # the nannies read it when they are created, in this process
    with dask.config.set(LOCAL_CLUSTER_CONFIG):
        return LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                            dashboard_address=None,
                            scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"})


class DaskExecutor(Executor):
    """Dask distributed: ``address`` of a running scheduler, an existing ``client``, or
    neither to start a ``LocalCluster`` of ``workers`` processes on 127.0.0.1."""

    name = "dask"

    def __init__(self, address: str | None = None, workers: int | None = None, client=None,
                 warm: bool = True, timeout_s: float = DEFAULT_DASK_TIMEOUT_S):
        self.address, self._client, self._own = address, client, client is None
        self.timeout_s = float(timeout_s)
        self.workers = int(workers) if workers else (None if address or client else default_workers())
        self._cluster = None
        self._warm = warm

    @property
    def client(self):
        self.start()
        return self._client

    def start(self):
        if self._client is not None:
            return
        from distributed import Client

        if self.address:
            import logging

            # distributed logs every failed connection attempt (~40 lines); the one error below says it
            log = logging.getLogger("distributed")
            level = log.level
            log.setLevel(logging.CRITICAL)
            try:
                self._client = Client(self.address, set_as_default=False, timeout=self.timeout_s)
            except (OSError, TimeoutError) as exc:
                raise RuntimeError(
                    f"cannot reach the Dask scheduler at {self.address} within {self.timeout_s:g} s "
                    f"({type(exc).__name__}); check the address, or give more time with --timeout") from None
            finally:
                log.setLevel(level)
        else:
            self._cluster = local_cluster(self.workers)
            self._client = Client(self._cluster, set_as_default=False)
        if self._warm:
            from evdiff.sweeps.runner import warm_up

            self._client.run(warm_up)
        self.workers = len(self._client.scheduler_info().get("workers", {})) or self.workers

    def close(self):
        if self._own and self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def describe(self) -> str:
        where = self.address or ("LocalCluster on 127.0.0.1" if self._cluster is not None else "client")
        return f"dask ({where}, {self.workers} workers)"

    def run_tasks(self, fn, tasks):
        from distributed import as_completed

        client = self.client
        futures = {}
        ac = as_completed(loop=client.loop)
        items = _task_items(tasks)
        n_inflight = 2 * max(1, self.workers or 1)

        def fill():
            for key, args in itertools.islice(items, max(0, n_inflight - len(futures))):
                f = client.submit(fn, *args, pure=False, key=f"evdiff-chunk-{key}-{os.urandom(4).hex()}")
                futures[f] = key
                ac.add(f)

        fill()
        try:
            while futures:
                f = next(ac)
                key = futures.pop(f)
                try:
                    res = f.result()
                except Exception as exc:  # noqa: BLE001 - a chunk that failed on the cluster
                    from distributed import KilledWorker

                    res = WorkerLost(f"{type(exc).__name__}: {exc}") if isinstance(exc, KilledWorker) else exc
                f.release()
                yield key, res
                fill()
        finally:
            if futures:
                client.cancel(list(futures))


def make_executor(executor="processes", workers: int | None = None, scheduler: str | None = None,
                  timeout_s: float = DEFAULT_DASK_TIMEOUT_S) -> Executor:
    """An executor by name ('processes', 'dask', 'serial'), or the given object."""
    if isinstance(executor, Executor):
        return executor
    if executor == "processes":
        if scheduler:
            raise ValueError("--scheduler is for the dask executor")
        return ProcessExecutor(workers)
    if executor == "dask":
        return DaskExecutor(address=scheduler, workers=workers, timeout_s=timeout_s)
    if executor == "serial":
        return SerialExecutor()
    raise ValueError(f"unknown executor '{executor}' (processes, dask or serial)")


__all__ = ["DaskExecutor", "Executor", "ProcessExecutor", "SerialExecutor", "WorkerLost", "default_workers",
           "local_cluster", "make_executor"]
