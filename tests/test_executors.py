"""The same records, bit for bit, whichever executor ran the jobs: this process, a local
process pool, or a real Dask cluster (a scheduler and a worker started as their own
processes, the worker behind a nanny, which sets one BLAS thread).

The serial and pool runs are made in a subprocess whose BLAS is told to use two threads, as
an unset environment gives on a multi-core machine: without the one-thread limit that every
executor puts around a job, the low modes of the near-crystals (degenerate, so their
eigenvectors are any rotation within the degenerate space) would come out differently and
their participation ratios with them.
"""

import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import forcehet
from forcehet.system.packing import Packing

pytest.importorskip("distributed")

PYTHON_DIR = str(Path(forcehet.__file__).resolve().parents[1])  # the forcehet under test
#: Jobs of the tiny plan: near-crystals with degenerate low modes (C1, C2), one with more
#: vacancies, a bidisperse crystal and an amorphous packing.
KEYS = ["i/C1/seed0", "i/C2/seed0", "i/C9/seed0", "ii/C6/seed0", "amorphous/A1/seed0"]

RUNNER = """
import pickle
import sys

from forcehet.study.plan import jobs, scale
from forcehet.study.sweep import run_jobs

if __name__ == "__main__":  # the pool's spawned workers import this file again
    out, workers, scheduler_file, keys = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4:]
    todo = [j for j in jobs(scale("tiny")) if j.key in keys]
    assert len(todo) == len(keys)
    scheduler = None
    if scheduler_file:
        from distributed import Client

        scheduler = Client(scheduler_file=scheduler_file, timeout=60)
        scheduler.wait_for_workers(1, timeout=60)
    records = {job.key: rec for job, rec in run_jobs(todo, workers=workers, scheduler=scheduler)}
    if scheduler is not None:
        scheduler.close()
    with open(out, "wb") as f:
        pickle.dump(records, f)
"""


def _env(blas_threads=None) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (PYTHON_DIR, env.get("PYTHONPATH")) if p)
    if blas_threads is not None:
        for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            env[name] = str(blas_threads)
    return env


def _records(tmp_path, name, workers=1, scheduler_file="", blas_threads=None) -> dict:
    script = tmp_path / "runner.py"
    script.write_text(RUNNER)
    out = tmp_path / f"{name}.pkl"
    cmd = [sys.executable, str(script), str(out), str(workers), scheduler_file, *KEYS]
    r = subprocess.run(
        cmd, env=_env(blas_threads), capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert r.returncode == 0, r.stderr[-3000:]
    with open(out, "rb") as f:
        return pickle.load(f)


def _leaves(value, path=""):
    """(path, leaf) for every number, string and array of a nested record."""
    if isinstance(value, Packing):
        for name in ("positions", "radii", "box", "periodic"):
            yield f"{path}.{name}", np.asarray(getattr(value, name))
    elif isinstance(value, dict):
        for k in sorted(value, key=str):
            if not str(k).endswith(("wall_time", "cpu_time")):  # timings: the only fields not
                yield from _leaves(value[k], f"{path}/{k}")  # a function of the job
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            yield from _leaves(v, f"{path}[{i}]")
    else:
        yield path, value


def assert_same_records(a: dict, b: dict, what: str) -> None:
    assert a.keys() == b.keys(), what
    for key in a:
        la, lb = dict(_leaves(a[key])), dict(_leaves(b[key]))
        assert la.keys() == lb.keys(), (what, key)
        for path, va in la.items():
            vb = lb[path]
            if isinstance(va, np.ndarray) or isinstance(vb, np.ndarray):
                assert np.array_equal(va, vb), f"{what}: {key}{path} differs"
                assert np.asarray(va).dtype == np.asarray(vb).dtype, f"{what}: {key}{path}"
            else:
                assert va == vb or (va != va and vb != vb), f"{what}: {key}{path}: {va} != {vb}"


@pytest.fixture
def dask_cluster(tmp_path):
    """A scheduler and one worker (one process behind a nanny, one thread) on the loopback;
    yields the scheduler file."""
    scheduler_file = tmp_path / "scheduler.json"
    env = _env()
    common = {"env": env, "cwd": tmp_path, "start_new_session": True}
    logs = [open(tmp_path / "scheduler.log", "w"), open(tmp_path / "worker.log", "w")]
    procs = []
    try:
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,  # `dask scheduler`, with this interpreter
                    "-m",
                    "distributed.cli.dask_scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(scheduler_file),
                ],
                stdout=logs[0],
                stderr=subprocess.STDOUT,
                **common,
            )
        )
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert procs[0].poll() is None, (tmp_path / "scheduler.log").read_text()
            assert time.monotonic() < deadline, "the scheduler did not start"
            time.sleep(0.1)
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,  # `dask worker`
                    "-m",
                    "distributed.cli.dask_worker",
                    "--scheduler-file",
                    str(scheduler_file),
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                ],
                stdout=logs[1],
                stderr=subprocess.STDOUT,
                **common,
            )
        )
        yield str(scheduler_file)
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        for f in logs:
            f.close()


def test_serial_pool_and_dask_cluster_give_the_same_bits(tmp_path, dask_cluster):
    serial = _records(tmp_path, "serial", workers=1, blas_threads=2)
    pooled = _records(tmp_path, "pool", workers=2, blas_threads=2)
    remote = _records(tmp_path, "dask", scheduler_file=dask_cluster)
    assert set(serial) == set(KEYS)
    for key in ("i/C1/seed0", "i/C2/seed0", "i/C9/seed0"):
        assert serial[key]["observables"]["omega"].size > 0
        assert serial[key]["observables"]["participation_ratio"].size > 0
    assert_same_records(serial, pooled, "pool vs serial")
    assert_same_records(serial, remote, "Dask vs serial")
    # different configurations do differ (the comparison can see a difference)
    assert not np.array_equal(
        serial["i/C1/seed0"]["packing"].positions, serial["i/C9/seed0"]["packing"].positions
    )
