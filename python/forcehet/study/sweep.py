"""Run many jobs: in a local process pool (default) or on a Dask distributed cluster.

Every job is a pure function of its parameters, so results are the same whichever executor
ran them; the caller (one process) is the only writer of the store.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from forcehet.study.jobs import run_job

log = logging.getLogger(__name__)


def _serial(jobs, fn) -> Iterator:
    for job in jobs:
        yield job, fn(job)


def _pool(jobs, fn, workers: int) -> Iterator:
    # spawn: workers start clean (no inherited threads or open HDF5 handles).
    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as ex:
        pending = {ex.submit(fn, job): job for job in jobs}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                yield pending.pop(fut), fut.result()


def _dask(jobs, fn, scheduler) -> Iterator:
    from distributed import Client, as_completed

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        futures = {
            client.submit(fn, job, key=f"forcehet-{job.key}", pure=False): job for job in jobs
        }
        for fut in as_completed(list(futures)):
            yield futures[fut], fut.result()
    finally:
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
        fn: the job runner (run_job by default).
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
