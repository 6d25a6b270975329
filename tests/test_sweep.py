"""Sweeps: the same records whichever executor ran the jobs (serial, process pool, Dask)."""

import numpy as np
import pytest

from forcehet.study.plan import Job
from forcehet.study.sweep import run_jobs

JOBS = [
    Job(f"i/{lab}/seed{s}", "vacancies", {"cells": 3, "label": lab, "seed": s})
    for lab in ("C6", "C12")
    for s in (0, 1)
]


def _by_key(results):
    return {job.key: rec for job, rec in results}


def _same(a, b):
    assert a.keys() == b.keys()
    for key in a:
        pa, pb = a[key]["packing"], b[key]["packing"]
        np.testing.assert_array_equal(pa.positions, pb.positions)  # bitwise
        np.testing.assert_array_equal(a[key]["contacts"]["force"], b[key]["contacts"]["force"])
        assert a[key]["observables"]["z_mean"] == b[key]["observables"]["z_mean"]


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
