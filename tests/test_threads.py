"""Threads inside one call: results are bitwise the same on any number of threads, and the
thread count is set as documented (forcehet.set_num_threads, OMP_NUM_THREADS, the sweep's
per-worker share)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import forcehet
import forcehet as fh
from forcehet import _core
from forcehet.study import sweep
from forcehet.system import threads

PYTHON = str(Path(forcehet.__file__).resolve().parents[1])  # the forcehet under test

# Each packing spans several blocks of particles (_core.thread_block) and is above the size
# where the core starts threads; the random packing's neighbours are spread over all indices,
# the thin box takes the neighbour list's per-particle scan over images.
CHILD = r"""
import hashlib, json, sys
import numpy as np
import forcehet as fh

def digest(*arrays):
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()

def packings():
    p = fh.fcc(9, phi=0.742)
    rng = np.random.default_rng(3)
    keep = np.ones(p.n, bool)
    keep[rng.choice(p.n, round(0.06 * p.n), replace=False)] = False
    yield "vacancies", p.subset(keep).with_phi(0.742)
    rng = np.random.default_rng(5)
    radii = np.where(rng.random(3000) < 0.5, 0.5, 0.7)
    yield "random", fh.random_packing(3000, 0.66, seed=7, radii=radii)
    rng = np.random.default_rng(11)
    box = np.array([2.6, 24.0, 24.0])
    x = rng.random((2600, 3)) * box
    yield "thin", fh.Packing(x, np.full(2600, 0.5), box)

out = {"threads": fh.get_num_threads()}
for name, p in packings():
    ev = fh.evaluate(p)
    out[name + ":evaluate"] = digest(ev["forces"], [ev["energy"]])
    for method in ("fire", "cg", "lbfgs"):
        r = fh.minimize(p, method, max_steps=300)
        out[name + ":" + method] = [digest(r.packing.positions), r.energy.hex(), r.steps,
                                    r.evaluations, r.max_force.hex()]
    md = fh.run_md(p, 200, damping=0.1, temperature=1e-4, seed=1)
    out[name + ":md"] = digest(md.packing.positions, md.velocities)
print(json.dumps(out))
"""


def run_child(env_threads: str) -> dict:
    env = dict(os.environ, PYTHONPATH=PYTHON, OMP_NUM_THREADS=env_threads)
    done = subprocess.run(
        [sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_results_do_not_depend_on_the_thread_count():
    runs = {t: run_child(t) for t in ("1", "2", "3", "8")}
    for t, r in runs.items():
        assert r.pop("threads") == int(t)
    reference = runs["1"]
    assert len(reference) == 15
    for t in ("2", "3", "8"):
        assert runs[t] == reference, t


def test_threaded_forces_equal_the_single_threaded_loop():
    # The same packing evaluated through a minimiser's final evaluation on 1 and 4 threads
    # in this process: the two-pass threaded loop gives the one-pass loop's bits.
    p = fh.fcc(9, phi=0.75).with_phi(0.76)
    rng = np.random.default_rng(0)
    p = fh.Packing(p.positions + 0.01 * rng.standard_normal(p.positions.shape), p.radii, p.box)
    got = {}
    for n in (1, 4):
        with threads.num_threads(n), warnings.catch_warnings():
            warnings.simplefilter("ignore", fh.ConvergenceWarning)  # 50 steps: not converged
            r = fh.minimize(p, "fire", max_steps=50)
            got[n] = (r.packing.positions, r.energy, r.steps, r.max_force)
    assert np.array_equal(got[1][0], got[4][0])
    assert got[1][1:] == got[4][1:]


def test_set_and_get_num_threads():
    before = fh.get_num_threads()
    with threads.num_threads(3):
        assert fh.get_num_threads() == 3
        assert threads.num_threads_chosen()
    assert fh.get_num_threads() == before
    fh.set_num_threads(2)
    try:
        assert fh.get_num_threads() == 2
    finally:
        fh.set_num_threads(None)
    assert fh.get_num_threads() == before


@pytest.mark.parametrize("bad", [0, -1, 1025, 2.0, True, "2"])
def test_set_num_threads_rejects_bad_counts(bad):
    with pytest.raises(ValueError, match="n must be"):
        fh.set_num_threads(bad)
    with pytest.raises(ValueError, match="n must be"):
        _core.set_num_threads(-1)


def test_default_follows_omp_num_threads():
    code = "import forcehet as fh; print(fh.get_num_threads())"
    for value, expected in (("5", 5), ("3,2", 3)):
        env = dict(os.environ, PYTHONPATH=PYTHON, OMP_NUM_THREADS=value)
        done = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        assert int(done.stdout) == expected
    env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    env["PYTHONPATH"] = PYTHON
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert int(done.stdout) == threads.cores()


def test_sweep_workers_share_the_cores(monkeypatch):
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    cores = threads.cores()
    for workers in (1, 2, 3, cores, 4 * cores):
        assert sweep.threads_per_worker(workers) == max(1, cores // workers)
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    with threads.num_threads(7):  # a chosen count is every worker's
        assert sweep.threads_per_worker(2) == 7
