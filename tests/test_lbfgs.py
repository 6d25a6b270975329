"""The L-BFGS minimiser (cpp/include/forcehet/lbfgs.hpp, method "lbfgs")."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import forcehet as fh
from forcehet import _core


def _vacancies(cells=8, fraction=0.06, seed=0, phi=0.742):
    p = fh.fcc(cells, phi=phi)
    keep = np.ones(p.n, bool)
    keep[np.random.default_rng(seed).choice(p.n, round(fraction * p.n), replace=False)] = False
    return p.subset(keep).with_phi(phi)


def test_lbfgs_random_2000():
    p = fh.random_packing(2000, 0.742, seed=1)
    res = fh.minimize(p, method="lbfgs", ftol=1e-10)
    assert res.converged and res.stopped_by == "force" and res.method == "lbfgs"
    ev = fh.evaluate(res.packing)  # independent recomputation, fresh list
    fmax = np.linalg.norm(ev["forces"], axis=1).max()
    assert fmax <= 1e-10 * ev["mean_contact_force"] * (1 + 1e-6)
    assert res.energy < fh.energy(p)
    assert res.energy == pytest.approx(ev["energy"], rel=1e-12)
    assert res.evaluations >= res.steps


def test_lbfgs_reaches_the_cg_minimum():
    """From a vacancy crystal all three minimisers fall into the same minimum."""
    p = _vacancies()
    e = {m: fh.minimize(p, method=m, ftol=1e-11).energy for m in ("fire", "cg", "lbfgs")}
    assert e["lbfgs"] == pytest.approx(e["cg"], rel=1e-10)
    assert e["lbfgs"] == pytest.approx(e["fire"], rel=1e-10)


@pytest.mark.parametrize("memory", [1, 3, 30])
def test_lbfgs_memory(memory):
    p = _vacancies(cells=5, seed=2)
    res = fh.minimize(p, method="lbfgs", ftol=1e-10, lbfgs={"memory": memory})
    assert res.converged


def test_lbfgs_max_move_caps_every_step():
    """With max_move = 1e-3 and a single step, no particle moves more than 1e-3."""
    p = fh.random_packing(300, 0.742, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fh.ConvergenceWarning)
        res = fh.minimize(p, method="lbfgs", max_steps=1, lbfgs={"max_move": 1e-3})
    assert res.steps == 1 and not res.converged
    move = np.linalg.norm(res.packing.positions - p.positions, axis=1)
    assert move.max() <= 1e-3 * (1 + 1e-12)
    assert move.max() > 0.0
    assert res.energy < fh.energy(p)


def test_lbfgs_bad_parameters():
    p = fh.fcc(1)
    with pytest.raises(ValueError, match="memory"):
        fh.minimize(p, method="lbfgs", lbfgs={"memory": 0})
    with pytest.raises(ValueError, match="max_move"):
        fh.minimize(p, method="lbfgs", lbfgs={"max_move": -1.0})
    with pytest.raises(ValueError, match="unknown parameter"):
        fh.minimize(p, method="lbfgs", lbfgs={"nonsense": 1})
    assert isinstance(_core.LbfgsParams(), _core.LbfgsParams)
