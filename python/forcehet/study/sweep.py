"""Run many jobs: in this process, in a local process pool (default) or on a Dask cluster.

Every job is a pure function of its parameters, and every executor runs it through the same
worker function (:func:`run_pinned`), which limits the BLAS and OpenMP libraries to one
thread: the order of a multi-threaded reduction inside LAPACK changes the last bits of the
normal modes (and with them the participation ratio of degenerate modes), so without the limit
a Dask worker (whose nanny sets one BLAS thread) and a local run would disagree. With it,
serial, pool and Dask give bitwise the same records. The caller (one process) is the only
writer of the store.

Stopping. The iterator returned by :func:`run_jobs` must be closed when the caller stops early
(an exception, KeyboardInterrupt, :class:`Terminated`): use it in a ``with
contextlib.closing(...)`` block or exhaust it. Closing it cancels the jobs not started yet
(they are not run) and terminates the pool's worker processes at once; a Dask run cancels its
futures. Pool workers ignore SIGINT (a Ctrl-C to the process group reaches them too, and only
the parent decides what to do with it) and die with their parent on Linux.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing as mp
import signal
import sys
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from forcehet.study.jobs import run_job
from forcehet.system import threads

log = logging.getLogger(__name__)

#: Seconds to wait for a terminated worker before killing it.
_TERMINATE_GRACE = 2.0
#: Seconds between the main thread's wake-ups while it waits for jobs: a signal may be
#: delivered to another thread, and its Python handler runs only when the main thread wakes.
_POLL = 0.2


class Terminated(BaseException):
    """Raised in the main thread by the SIGTERM handler of :func:`raise_on_sigterm`.

    A BaseException, like KeyboardInterrupt, so that no ``except Exception`` swallows it.
    """

    def __init__(self, signum: int = signal.SIGTERM):
        super().__init__(f"terminated by signal {signum}")
        self.signum = signum


def _raise_terminated(signum, frame):
    raise Terminated(signum)


@contextlib.contextmanager
def raise_on_sigterm():
    """Within the block, SIGTERM raises :class:`Terminated` in the main thread (as SIGINT
    raises KeyboardInterrupt), so that cleanup code runs; the old handler is restored after."""
    old = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _blas_libraries_loaded() -> None:
    # threadpoolctl limits the libraries already loaded: load SciPy's BLAS/LAPACK (NumPy's is
    # loaded with numpy) before limiting, not lazily inside the job.
    import scipy.linalg
    import scipy.sparse.linalg  # noqa: F401


def run_pinned(fn: Callable, job):
    """fn(job) with BLAS and OpenMP limited to one thread (the worker function of every
    executor)."""
    from threadpoolctl import threadpool_limits

    _blas_libraries_loaded()
    with threadpool_limits(limits=1):
        return fn(job)


def threads_per_worker(workers: int) -> int:
    """Core threads of each of `workers` pool processes: the chosen count (OMP_NUM_THREADS or
    forcehet.set_num_threads in this process) if there is one, else max(1, cores // workers),
    so that processes times threads do not exceed the cores."""
    if threads.num_threads_chosen():
        return threads.get_num_threads()
    return max(1, threads.cores() // workers)


def _pool_worker_init(core_threads: int = 1) -> None:
    threads.set_num_threads(core_threads)
    # The parent handles Ctrl-C and terminates the workers; a worker that took SIGINT itself
    # would print a traceback per process.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        pr_set_pdeathsig = 1
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, int(signal.SIGTERM))


def _serial(jobs, fn) -> Iterator:
    for job in jobs:
        yield job, run_pinned(fn, job)


def _stop_pool(ex: ProcessPoolExecutor) -> None:
    """Cancel what has not started, terminate the running workers, reap them."""
    # shutdown() forgets the processes and the manager thread: take them first. (Python 3.14
    # has ProcessPoolExecutor.terminate_workers(); before it, only these attributes.)
    procs = list((getattr(ex, "_processes", None) or {}).values())
    manager = getattr(ex, "_executor_manager_thread", None)
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in procs:
        p.join(_TERMINATE_GRACE)
        if p.is_alive():
            p.kill()
            p.join()
    if manager is not None:
        manager.join(_TERMINATE_GRACE)


def _pool(jobs, fn, workers: int) -> Iterator:
    # spawn: workers start clean (no inherited threads or open HDF5 handles).
    ex = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=mp.get_context("spawn"),
        initializer=_pool_worker_init,
        initargs=(threads_per_worker(workers),),
    )
    finished = False
    try:
        pending = {ex.submit(run_pinned, fn, job): job for job in jobs}
        while pending:
            done, _ = wait(pending, timeout=_POLL, return_when=FIRST_COMPLETED)
            for fut in done:
                yield pending.pop(fut), fut.result()
        finished = True
    finally:
        if finished:
            ex.shutdown(wait=True)
        else:
            _stop_pool(ex)


def _dask(jobs, fn, scheduler) -> Iterator:
    from distributed import Client, wait

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    pending = {}
    try:
        pending = {
            client.submit(run_pinned, fn, job, key=f"forcehet-{job.key}", pure=False): job
            for job in jobs
        }
        while pending:
            try:
                done, _ = wait(list(pending), timeout=_POLL, return_when="FIRST_COMPLETED")
            except TimeoutError:
                continue
            for fut in done:
                yield pending.pop(fut), fut.result()
    finally:
        if pending:
            with contextlib.suppress(Exception):
                client.cancel(list(pending))
        if client is not scheduler:
            client.close()


def run_jobs(
    jobs: Iterable, *, workers: int = 1, scheduler=None, fn: Callable = run_job
) -> Iterator:
    """Yield (job, record) as jobs finish.

    Args:
        jobs: Job objects.
        workers: local processes (1: in this process, no pool).
        scheduler: a Dask scheduler address or distributed.Client; replaces the local pool.
        fn: the job runner (run_job by default); a module-level function (it is pickled).

    Close the returned iterator to stop early (see the module's docstring).
    """
    jobs = list(jobs)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if scheduler is not None:
        log.info("running %d jobs on the Dask cluster at %s", len(jobs), scheduler)
        yield from _dask(jobs, fn, scheduler)
    elif workers == 1 or len(jobs) <= 1:
        yield from _serial(jobs, fn)
    else:
        yield from _pool(jobs, fn, workers)
