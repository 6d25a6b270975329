"""Regression tests of reliability bugs fixed in the public API: each failed on the code of
commit a5a80c5 (checked by running this file against that commit's python/ with the same
core) and passes now. The MD and FIRE units tests check that runs are scale-free in k."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import forcehet as fh

PYTHON_DIR = os.path.dirname(os.path.dirname(os.path.abspath(fh.__file__)))  # forcehet under test


def test_sediment_with_strong_gravity_is_refused_naming_gravity():
    # used to return phi_bulk = NaN with jammed = True
    with pytest.raises(ValueError, match="gravity"):
        fh.sediment((3, 3, 10), fraction=0.06, gravity=0.1)


def test_sediment_whose_surface_would_end_below_the_base_is_refused():
    # at gravity 10 the surface ended below the base and a result was returned
    with pytest.raises(ValueError, match="gravity"):
        fh.sediment((3, 3, 10), fraction=0.06, gravity=10.0)


def test_packing_equality_is_value_equality():
    a, b = fh.fcc(2), fh.fcc(2)
    assert a is not b and a == b
    assert a != fh.fcc(2, phi=0.75)


def test_subset_takes_a_slice():
    crystal = fh.fcc(2)
    sub = crystal.subset(slice(1, None))
    assert sub.n == crystal.n - 1
    assert np.array_equal(sub.positions, crystal.positions[1:])


def test_max_steps_beyond_the_core_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match="max_steps"):
        fh.minimize(fh.fcc(1), max_steps=10**30)


def test_progress_true_logs(caplog):
    keep = np.ones(32, bool)
    keep[0] = False
    p = fh.fcc(2).subset(keep)
    with caplog.at_level(logging.INFO, logger="forcehet.relax"):
        fh.minimize(p, method="fire", progress=True, progress_every=10)
    assert any("fire" in r.getMessage() for r in caplog.records)


@pytest.mark.parametrize(
    "make_seed", [lambda: np.random.default_rng(1), lambda: np.random.SeedSequence(1)]
)
def test_protocols_take_a_generator_or_seed_sequence_and_store_an_int(make_seed):
    r = fh.vacancies(1, 0.25, seed=make_seed())
    seed = r.params["seed"]
    assert isinstance(seed, int)
    again = fh.vacancies(1, 0.25, seed=seed)
    assert again.packing == r.packing
    assert np.array_equal(again.selected, r.selected)


def test_a_3x3_cell_and_a_scalar_box_are_boxes():
    p = fh.fcc(1)
    assert fh.Packing(p.positions, p.radii, np.diag(p.box)) == p
    cube = fh.Packing(p.positions, p.radii, float(p.box[0]))
    assert np.array_equal(cube.box, np.full(3, p.box[0]))


# ---------------------------------------------------------------------------------------------
# MD is scale-free in k: times in sqrt(m / k), temperatures in k d0^2


def _vacancy_packing():
    crystal = fh.fcc(2, phi=0.742)
    keep = np.ones(crystal.n, bool)
    keep[[0, 5, 17]] = False
    return crystal.subset(keep).with_phi(0.742)


KS = (1e-6, 1.0, 1e6)
#: measured: positions agree to 2e-15 d0 (a few ulps of the coordinates); allow 1e-12
POSITION_TOL = 1e-12


def test_quench_is_the_same_at_every_k():
    p = _vacancy_packing()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fh.ConvergenceWarning)
        runs = {k: fh.relax.quench(p, model=fh.Model(k=k), max_steps=3000) for k in KS}
    ref = runs[1.0]
    for k, r in runs.items():
        assert np.max(np.abs(r.packing.positions - ref.packing.positions)) <= POSITION_TOL
        assert r.steps == ref.steps
        assert r.energy == pytest.approx(k * ref.energy, rel=1e-9)


def test_langevin_trajectories_are_the_same_at_every_k():
    p = _vacancy_packing()
    runs = {
        k: fh.run_md(
            p, 300, model=fh.Model(k=k), damping=0.5, temperature=1e-4, seed=7, record_every=50
        )
        for k in KS
    }
    ref = runs[1.0]
    for k, r in runs.items():
        assert np.max(np.abs(r.packing.positions - ref.packing.positions)) <= POSITION_TOL
        # velocities in d0 sqrt(k / m): the same numbers at every k
        assert np.max(np.abs(r.velocities - ref.velocities)) <= POSITION_TOL
        assert r.energy == pytest.approx(k * ref.energy, rel=1e-9)
        assert np.allclose(r.trace["energy"], k * ref.trace["energy"], rtol=1e-9, atol=0)


def test_fire_is_the_same_at_every_k():
    # FIRE's times are in sqrt(m / k) (minimize), so the same packing relaxes the same way
    # at every k. Run in a child process so that a crash is reported, not hidden.
    code = textwrap.dedent(
        """
        import warnings
        import numpy as np
        import forcehet as fh
        warnings.simplefilter("ignore", fh.ConvergenceWarning)
        crystal = fh.fcc(2, phi=0.742)
        keep = np.ones(crystal.n, bool)
        keep[[0, 5, 17]] = False
        p = crystal.subset(keep).with_phi(0.742)
        runs = {k: fh.minimize(p, "fire", max_steps=2000, model=fh.Model(k=k))
                for k in (1e-6, 1.0, 1e6)}
        ref = runs[1.0]
        for k, r in runs.items():
            dx = np.max(np.abs(r.packing.positions - ref.packing.positions))
            print(k, dx, r.steps, ref.steps, r.energy / (k * ref.energy))
        """
    )
    env = dict(os.environ, PYTHONPATH=PYTHON_DIR)
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env
    )
    assert proc.returncode == 0, proc.stderr[-500:]
    for line in proc.stdout.splitlines():
        _k, dx, steps, ref_steps, ratio = line.split()
        assert float(dx) <= POSITION_TOL and steps == ref_steps, proc.stdout
        assert abs(float(ratio) - 1.0) <= 1e-9, proc.stdout
