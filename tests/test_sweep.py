"""Sweeps: the same records whichever executor ran the jobs (serial, process pool, Dask);
every job runs with one BLAS thread; closing the iterator early stops the pool at once."""

import contextlib
import os
import time

import numpy as np
import pytest

from forcehet.study.plan import Job
from forcehet.study.sweep import run_jobs

JOBS = [
    Job(f"i/{lab}/seed{s}", "vacancies", {"cells": 3, "label": lab, "seed": s})
    for lab in ("C6", "C12")
    for s in (0, 1)
] + [Job("i/C1/seed0", "vacancies", {"cells": 3, "label": "C1", "seed": 0, "modes_k": 12})]


def _by_key(results):
    return {job.key: rec for job, rec in results}


def _same(a, b):
    assert a.keys() == b.keys()
    for key in a:
        pa, pb = a[key]["packing"], b[key]["packing"]
        np.testing.assert_array_equal(pa.positions, pb.positions)  # bitwise
        np.testing.assert_array_equal(a[key]["contacts"]["force"], b[key]["contacts"]["force"])
        assert a[key]["observables"]["z_mean"] == b[key]["observables"]["z_mean"]
        for name in ("omega", "participation_ratio"):  # degenerate modes: BLAS threads show
            if name in a[key]["observables"]:
                assert np.array_equal(a[key]["observables"][name], b[key]["observables"][name])


def test_pool_equals_serial():
    serial = _by_key(run_jobs(JOBS, workers=1))
    pooled = _by_key(run_jobs(JOBS, workers=2))
    _same(serial, pooled)
    # different seeds give different configurations
    assert not np.array_equal(
        serial["i/C6/seed0"]["packing"].positions[:10],
        serial["i/C6/seed1"]["packing"].positions[:10],
    )


def test_dask_local_cluster_equals_serial():
    distributed = pytest.importorskip("distributed")
    serial = _by_key(run_jobs(JOBS, workers=1))
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = _by_key(run_jobs(JOBS, scheduler=client))
    _same(serial, remote)


def test_bad_workers():
    with pytest.raises(ValueError, match="workers"):
        list(run_jobs(JOBS, workers=0))


def blas_threads(job) -> int:
    """The most threads any loaded BLAS/OpenMP library would use (a job for run_jobs)."""
    from threadpoolctl import threadpool_info

    return max(lib["num_threads"] for lib in threadpool_info())


@pytest.mark.parametrize("workers", [1, 2])
def test_every_job_runs_with_one_blas_thread(workers):
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=2):  # as a two-core machine gives when nothing is set
        assert blas_threads(None) == 2
        got = [n for _, n in run_jobs(JOBS[:2], workers=workers, fn=blas_threads)]
    assert got == [1, 1]


def sleepy(job) -> int:
    """The first job returns at once, the others sleep long (a job for run_jobs)."""
    (job.params["dir"] / f"{job.key}.started").write_text(str(os.getpid()))
    if job.key != "0":
        time.sleep(60)
    return os.getpid()


def test_closing_the_pool_early_cancels_and_terminates(tmp_path):
    psutil = pytest.importorskip("psutil")
    jobs = [Job(str(i), "sleep", {"dir": tmp_path}) for i in range(8)]
    with contextlib.closing(run_jobs(jobs, workers=2, fn=sleepy)) as results:
        job, _ = next(results)
        assert job.key == "0"
        deadline = time.monotonic() + 30
        while len(list(tmp_path.glob("*.started"))) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)  # both workers inside a sleeping job
        t0 = time.monotonic()
    assert time.monotonic() - t0 < 5  # not drained: the sleeping jobs were not waited for
    started = list(tmp_path.glob("*.started"))
    assert len(started) <= 1 + 2 + 2  # the first, then at most the workers' jobs and a queued one
    workers = []
    for pid in {int(f.read_text()) for f in started}:
        with contextlib.suppress(psutil.NoSuchProcess):
            workers.append(psutil.Process(pid))
    _, alive = psutil.wait_procs(workers, timeout=5)
    assert not alive
