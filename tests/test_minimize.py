"""FIRE and CG: convergence checked independently, progress callbacks, non-convergence.

The residual force of a minimised packing is recomputed twice, with forcehet.forces (a fresh
list, no skin) and with a NumPy minimum-image force sum written here, and compared with the
stopping rule max_i |F_i| <= ftol <F>, <F> the mean contact force also computed in NumPy.
"""

from __future__ import annotations

import numpy as np
import pytest

import forcehet

N_BIG = 2000
PHI = 0.742
SEED = 20240601


def numpy_forces(x, radii, box):
    """Harmonic forces (N, 3) and contact forces (C,) by minimum image; needs L > 2 reach."""
    assert np.all(box > 2 * 2 * radii.max())
    n = len(x)
    f = np.zeros_like(x)
    fc = []
    for start in range(0, n, 250):  # rows in chunks to keep memory small
        rows = np.arange(start, min(n, start + 250))
        d = x[None, :, :] - x[rows, None, :]  # (rows, N, 3): x_j - x_i
        d -= box * np.round(d / box)
        r = np.linalg.norm(d, axis=2)
        dij = radii[rows, None] + radii[None, :]
        touch = (r < dij) & (rows[:, None] != np.arange(n)[None, :])
        mag = np.where(touch, 2.0 * (dij - r), 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(touch[..., None], d / r[..., None], 0.0)
        f[rows] -= np.einsum("ij,ijk->ik", mag, unit)  # pushed away from every j
        upper = touch & (np.arange(n)[None, :] > rows[:, None])  # each contact once
        fc.append(mag[upper])
    return f, np.concatenate(fc)


@pytest.fixture(scope="module")
def start():
    return forcehet.random_packing(N_BIG, PHI, seed=SEED)


@pytest.fixture(scope="module", params=["fire", "cg"])
def minimised(request, start):
    return request.param, forcehet.minimize(start, request.param)


def test_converged_by_force(minimised):
    method, res = minimised
    assert res.converged and res.stopped_by == "force", res.summary()
    assert res.method == method
    assert res.steps > 10 and res.evaluations >= res.steps
    assert res.ftol == forcehet.DEFAULT_FTOL


def test_residual_force_recomputed(minimised):
    _, res = minimised
    p = res.packing
    f_core = forcehet.forces(p)
    f_np, fc = numpy_forces(p.positions, p.radii, p.box)
    mean_f = fc.mean()
    criterion = res.ftol * mean_f
    assert np.linalg.norm(f_core, axis=1).max() <= criterion
    assert np.linalg.norm(f_np, axis=1).max() <= criterion
    # The reported figures are those of the final packing.
    np.testing.assert_allclose(res.mean_contact_force, mean_f, rtol=1e-10)
    # Net forces near 1e-12 are sums of contact forces near 0.1: their rounding depends on the
    # order of the sum (list with skin, fresh list), a few ulps of the contact forces.
    rounding = 100 * np.finfo(float).eps * fc.max()
    np.testing.assert_allclose(
        res.max_force, np.linalg.norm(f_core, axis=1).max(), rtol=0, atol=rounding
    )
    assert res.contacts == fc.size
    np.testing.assert_allclose(res.energy, forcehet.energy(p), rtol=1e-12)
    np.testing.assert_allclose(res.pressure, forcehet.pressure(p), rtol=1e-12)


def test_energy_decreased(minimised, start):
    _, res = minimised
    e0 = forcehet.energy(start)
    assert res.energy < 0.5 * e0  # random overlaps relax a lot
    assert res.pressure > 0  # phi = 0.742 is far above jamming: still jammed
    # The box and radii are those of the start; the input was not modified.
    np.testing.assert_array_equal(res.packing.box, start.box)
    np.testing.assert_array_equal(res.packing.radii, start.radii)
    assert forcehet.energy(start) == e0


def test_fire_and_cg_small_agree_on_minimum():
    """From the same start, both minimisers reach minima of low residual; on a tiny packing
    of 2 overlapping spheres both find the exact minimum (no overlap left)."""
    p = forcehet.Packing(
        np.array([[1.0, 1.0, 1.0], [1.6, 1.1, 0.9]]),
        np.array([0.5, 0.5]),
        np.array([5.0, 5.0, 5.0]),
    )
    for method in ("fire", "cg"):
        res = forcehet.minimize(p, method, force_tol=1e-12)
        assert res.converged
        d = res.packing.positions[1] - res.packing.positions[0]
        # Either just touching (energy ~ 0) or separated.
        assert np.linalg.norm(d) >= 1.0 - 1e-11
        assert res.energy < 1e-22


@pytest.mark.parametrize("method", ["fire", "cg"])
def test_progress_callback_and_interrupt(method):
    p = forcehet.random_packing(200, PHI, seed=7)
    seen = []

    def cb(info):
        seen.append(dict(info))
        return len(seen) < 3  # False on the third call: stop

    with pytest.warns(forcehet.ConvergenceWarning, match="interrupted"):
        res = forcehet.minimize(p, method, progress=cb, progress_every=5)
    assert res.stopped_by == "interrupted" and not res.converged
    assert len(seen) == 3
    assert [s["step"] for s in seen] == [5, 10, 15]
    assert res.steps == 15
    for s in seen:
        assert set(s) >= {"step", "evaluations", "energy", "max_force", "mean_contact_force"}
        assert np.isfinite(s["energy"]) and s["max_force"] > 0
    assert seen[-1]["energy"] <= seen[0]["energy"]


@pytest.mark.parametrize("method", ["fire", "cg"])
def test_callback_returning_none_keeps_going(method):
    p = forcehet.random_packing(100, PHI, seed=8)
    calls = []
    res = forcehet.minimize(
        p, method, progress=lambda info: calls.append(info["step"]), progress_every=10
    )
    assert res.converged and len(calls) >= 1


@pytest.mark.parametrize("method", ["fire", "cg"])
def test_callback_exception_propagates(method):
    p = forcehet.random_packing(100, PHI, seed=9)

    def cb(info):
        raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        forcehet.minimize(p, method, progress=cb, progress_every=1)


@pytest.mark.parametrize("method", ["fire", "cg"])
def test_max_steps_warns(method):
    p = forcehet.random_packing(200, PHI, seed=10)
    with pytest.warns(forcehet.ConvergenceWarning, match="max_steps"):
        res = forcehet.minimize(p, method, max_steps=3)
    assert not res.converged and res.stopped_by == "max_steps" and res.steps == 3
    assert res.energy < forcehet.energy(p)


def test_absolute_force_tol():
    p = forcehet.random_packing(200, PHI, seed=12)
    res = forcehet.minimize(p, "cg", force_tol=1e-9)
    assert res.converged
    assert np.linalg.norm(forcehet.forces(res.packing), axis=1).max() <= 1e-9


def test_parameter_overrides():
    p = forcehet.random_packing(100, PHI, seed=13)
    res = forcehet.minimize(p, "fire", fire={"dt_max": 0.3, "n_delay": 5})
    assert res.converged
    res = forcehet.minimize(p, "cg", cg={"line_tol": 0.05, "restart_every": 50})
    assert res.converged
    with pytest.raises(ValueError, match="fire"):
        forcehet.minimize(p, "fire", fire={"no_such_parameter": 1})
    with pytest.raises(ValueError, match="fire"):
        forcehet.minimize(p, "fire", fire={"dt_min": 1.0, "dt_start": 0.1})
    with pytest.raises(ValueError, match="cg"):
        forcehet.minimize(p, "cg", cg={"line_tol": 2.0})


@pytest.mark.parametrize("method", ["fire", "cg"])
@pytest.mark.parametrize("cells", [1, 2])
def test_perturbed_small_crystal_relaxes_back(method, cells):
    """fcc with 1 or 2 cells (a box shorter than, or about, twice the reach: pairs through
    several images) displaced at random relaxes back to the crystal's energy and pressure."""
    p = forcehet.fcc(cells, phi=PHI)
    a = (forcehet.PHI_FCC / PHI) ** (1.0 / 3.0)
    rng = np.random.default_rng(100 + cells)
    moved = p.with_positions(p.positions + rng.normal(0.0, 2e-4, p.positions.shape))
    assert forcehet.energy(moved) > forcehet.energy(p) * (1 + 1e-6)
    res = forcehet.minimize(moved, method, ftol=1e-12)
    assert res.converged
    np.testing.assert_allclose(res.energy / p.n, 6 * (1 - a) ** 2, rtol=1e-9)
    np.testing.assert_allclose(res.pressure, 2 * np.sqrt(2) * 2 * (1 - a) / a**2, rtol=1e-9)
    assert res.contacts == 6 * p.n
    np.testing.assert_allclose(res.energy, forcehet.energy(res.packing), rtol=1e-12)


def test_cg_line_search_never_sticks_at_zero_step():
    # Protocol (ii) C11 at N = 256, seed 0: a secant through two points past the line's
    # minimum once pointed behind alpha = 0, and CG then stood still for its whole step
    # budget (max |F| 3.9e-3 after 1e6 steps). FIRE and L-BFGS reach the minimum in a few
    # hundred steps; CG must too, and to the same energy.
    import warnings

    from forcehet.errors import ConvergenceWarning

    start = forcehet.protocols.bidisperse(4, label="C11", seed=0, method="lbfgs")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)  # stopping by max_steps fails
        cg = forcehet.minimize(start.initial, method="cg", max_steps=20_000)
    assert cg.converged and cg.steps < 5_000
    # the same basin as L-BFGS here (at this strong disorder another minimum would be
    # physics, not a failure: the energy is compared loosely)
    assert cg.energy == pytest.approx(start.minimization.energy, rel=1e-6)
