"""The descent-then-Newton minimiser (cpp/include/forcehet/newton.hpp): the same minima as CG,
fewer evaluations than L-BFGS near jamming, the fall-back from an indefinite Hessian,
determinism and parameter checks."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet.protocols import vacancies
from forcehet.system.lattice import random_packing


def _near_minimum(p: fh.Packing) -> fh.Packing:
    """p relaxed with CG to 1e-4 <F>: a start inside one basin for both methods."""
    return fh.minimize(p, method="cg", ftol=1e-4).packing


def _same_minimum(a, b):
    assert a.converged and b.converged
    assert abs(a.energy - b.energy) <= 1e-12 * abs(b.energy)
    np.testing.assert_allclose(a.packing.positions, b.packing.positions, rtol=0, atol=1e-8)


def test_same_minimum_as_cg_on_a_small_jammed_packing():
    start = _near_minimum(random_packing(128, 0.70, 3))
    cg = fh.minimize(start, method="cg", ftol=1e-13)
    newton = fh.minimize(start, method="newton", ftol=1e-13)
    _same_minimum(newton, cg)
    # Quadratic convergence from 1e-4 to 1e-13 needs a handful of steps with the exact
    # Hessian (hundreds with a wrong tension term).
    assert 1 <= newton.extra["newton_steps"] <= 8 and newton.extra["factorizations"] >= 1
    assert newton.pressure == pytest.approx(cg.pressure, rel=1e-9)


def test_same_minimum_as_cg_on_a_crystal_with_vacancies():
    cg = vacancies(3, 0.05, seed=2, method="cg", ftol=1e-13).minimization
    newton = vacancies(3, 0.05, seed=2, method="newton", ftol=1e-13).minimization
    _same_minimum(newton, cg)
    assert 1 <= newton.extra["newton_steps"] <= 8


def test_converges_near_jamming_with_fewer_evaluations_than_lbfgs():
    p = random_packing(2000, 0.64, 0)
    lbfgs = fh.minimize(p, method="lbfgs")
    newton = fh.minimize(p, method="newton")
    assert newton.converged and newton.stopped_by == "force"
    assert newton.max_force <= 1e-10 * newton.mean_contact_force
    assert 1 <= newton.extra["newton_steps"] <= 12
    assert newton.evaluations < lbfgs.evaluations
    # The same start, the same descent up to the switch: the same minimum here.
    assert newton.energy == pytest.approx(lbfgs.energy, rel=1e-12)


def test_indefinite_start_falls_back_and_converges():
    # Newton from the random start itself: the Hessian there is indefinite.
    p = random_packing(300, 0.64, 5)
    r = fh.minimize(p, method="newton", newton={"switch_ftol": 0.99, "descent_steps": 50})
    assert r.extra["fallbacks"] >= 1
    assert r.extra["failed_factorizations"] >= 1
    assert r.converged and r.max_force <= 1e-10 * r.mean_contact_force


def test_fire_descent_reaches_the_same_minimum():
    start = _near_minimum(random_packing(128, 0.70, 4))
    cg = fh.minimize(start, method="cg", ftol=1e-13)
    newton = fh.minimize(start, method="newton", ftol=1e-13, newton={"descent": "fire"})
    _same_minimum(newton, cg)


def test_deterministic():
    p = random_packing(400, 0.66, 1)
    a = fh.minimize(p, method="newton")
    b = fh.minimize(p, method="newton")
    assert np.array_equal(a.packing.positions, b.packing.positions)
    assert a.evaluations == b.evaluations and a.energy == b.energy


@pytest.mark.parametrize(
    "name, value",
    [
        ("descent", "bfgs"),
        ("switch_ftol", 0.0),
        ("switch_ftol", 1.0),
        ("shift", 0.0),
        ("shift", float("nan")),
        ("max_shift", 1e-12),
        ("max_move", 0.0),
        ("max_move", 2.0),
        ("max_backtracks", 0),
        ("solve_tol", 1.0),
        ("max_cg", 0),
        ("descent_steps", -1),
    ],
)
def test_bad_parameters_name_the_parameter(name, value):
    p = fh.fcc(2).subset(slice(1, None))
    with pytest.raises(ValueError, match=name):
        fh.minimize(p, method="newton", newton={name: value})


def test_unknown_parameter():
    with pytest.raises(ValueError, match="newton: unknown parameter 'tolerance'"):
        fh.minimize(fh.fcc(2), method="newton", newton={"tolerance": 1.0})
