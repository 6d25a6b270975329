"""Stability at the extremes: a single vacancy, heavy dilution, strong size
disorder, a hair above jamming, phi = 0.9, one fcc cell, overlaps of 1e-9 and N = 256,000.

Every case checks: no NaN, convergence (or a clear error), force balance recomputed
independently of the minimiser, the contact numbers z against what they must be, and, where
the packing is a mechanical equilibrium, the zero modes of its Hessian (`_check_zero_modes`):
after rattler removal exactly the 3 uniform translations, every other eigenvalue positive and
far above round-off. N = 256,000 is the exception (see its test).
"""

from __future__ import annotations

import resource
from fractions import Fraction

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import forcehet as fh
from forcehet.protocols.jamming import jammed
from forcehet.vibrations import relative
from forcehet.vibrations.normal_modes import ZERO_TOL

EPS = np.finfo(float).eps
PHI = 0.742


def _vacancies(cells: int, fraction: float, seed: int) -> fh.Packing:
    """Protocol (i) start: fcc, round(fraction N) removed at random, back to phi = 0.742."""
    p = fh.fcc(cells, phi=PHI)
    keep = np.ones(p.n, bool)
    keep[np.random.default_rng(seed).choice(p.n, round(fraction * p.n), replace=False)] = False
    return p.subset(keep).with_phi(PHI)


def _pairs_numpy(p: fh.Packing):
    """Independent all-pairs reference (minimum image; valid when every box side exceeds
    twice the largest contact distance): (i, j, r, d_ij) of every pair with r < d_ij."""
    x, rad, box = p.positions, p.radii, p.box
    assert np.all(box > 4.0 * rad.max())
    i, j = np.triu_indices(p.n, 1)
    out = []
    for lo in range(0, i.size, 2_000_000):  # chunks bound the memory of the reference
        a, b = i[lo : lo + 2_000_000], j[lo : lo + 2_000_000]
        dx = x[b] - x[a]
        dx -= box * np.round(dx / box)
        r = np.sqrt(np.einsum("ij,ij->i", dx, dx))
        dij = rad[a] + rad[b]
        hit = r < dij
        out.append((a[hit], b[hit], r[hit], dij[hit]))
    return tuple(np.concatenate(col) for col in zip(*out))


def _check_relaxed(res, ftol: float):
    """Converged, finite, forces balanced (recomputed), net force zero, energy finite."""
    assert res.converged, res.summary()
    q = res.packing
    ev = fh.evaluate(q)
    f = ev["forces"]
    assert np.all(np.isfinite(q.positions)) and np.all(np.isfinite(f))
    assert np.isfinite(ev["energy"]) and ev["energy"] == pytest.approx(res.energy, rel=1e-9)
    fmax = np.linalg.norm(f, axis=1).max()
    # Recomputed from scratch (fresh list, no skin) the criterion must still hold, up to the
    # round-off of the force sums (~eps L <F> per particle).
    assert fmax <= ftol * ev["mean_contact_force"] * (1 + 1e-6) + 50 * EPS * q.box.max()
    # Newton's third law: the net force on the whole packing vanishes to round-off.
    assert np.linalg.norm(f.sum(axis=0)) <= 1e-12 * max(1.0, ev["mean_contact_force"] * q.n)
    return ev


# Zero modes. tau = ZERO_TOL ||H||_inf (||H||_inf, the largest absolute row sum, bounds every
# |lambda|) separates zero from nonzero eigenvalues; it is the package's own modes.ZERO_TOL.
# Round-off in an exactly zero eigenvalue is at most about eps dim ||H|| (dense LAPACK
# eigensolver; < 4e-13 ||H|| for the dense cases here, > 250 times below tau), and the lowest
# nontrivial eigenvalue must clear tau by GAP: well separated on both sides.
GAP = 1e3
DENSE_MAX_ROWS = 1600  # up to here a full numpy.linalg.eigvalsh (<~0.5 s)


def _norm_inf(H) -> float:
    return float(abs(H).sum(axis=1).max())


def _dense_zero_modes(H) -> float:
    """Full spectrum of H (dense eigvalsh): exactly 3 eigenvalues with |lambda| <= tau, those
    at round-off, none below -tau, and the 4th above GAP tau. Returns the 4th eigenvalue."""
    dim = H.shape[0]
    norm = _norm_inf(H)
    tau = ZERO_TOL * norm
    roundoff = EPS * dim * norm
    assert 100 * roundoff < tau
    lam = np.linalg.eigvalsh(H.toarray())
    assert lam[0] >= -tau, f"negative eigenvalue {lam[0]:.3e}: not a minimum"
    assert np.count_nonzero(np.abs(lam) <= tau) == 3, lam[:8]
    assert np.abs(lam[:3]).max() <= roundoff
    assert lam[3] > GAP * tau, f"lowest nontrivial {lam[3]:.3e} vs tau {tau:.3e}"
    return float(lam[3])


def _count_below(H, shift: float) -> int:
    """Number of eigenvalues of H below `shift`, by Sylvester's law of inertia: the signs of
    the pivots of H - shift I = P^T L D L^T P (SuperLU with diagonal pivots only, a symmetric
    permutation, so U = D L^T)."""
    A = (H - shift * sp.identity(H.shape[0], format="csr")).tocsc()
    lu = spla.splu(
        A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
    )
    assert np.array_equal(lu.perm_r, lu.perm_c)  # symmetric permutation: inertia is valid
    return int(np.count_nonzero(lu.U.diagonal() < 0.0))


def _check_zero_modes(q: fh.Packing, inertia: bool = True, tol: float = 1e-10) -> dict:
    """Hessian of q with rattlers removed: the 3 uniform translations are null vectors to
    round-off, and no other eigenvalue lies at or below GAP tau (no negative one: a minimum;
    no extra zero: no floppy mode). Small Hessians: the full dense spectrum
    (`_dense_zero_modes`). Larger ones: forcehet.modes' sparse shift-invert Lanczos for the
    lowest eigenvalue above the deflated translations, and (inertia=True) an independent count
    of the eigenvalues of the full, non-deflated H below 0.999 times it, which must be 3.
    Returns tau, the lowest nontrivial eigenvalue and the Hessian size."""
    H, kept = fh.hessian(q, return_kept=True)
    c = fh.contacts(q)
    np.testing.assert_array_equal(kept, ~c.rattlers)
    dim = H.shape[0]
    assert dim == 3 * (q.n - c.n_rattlers)
    norm = _norm_inf(H)
    tau = ZERO_TOL * norm
    # Uniform translations: each row of H sums to zero up to the round-off of a sum of at most
    # `width` terms (the diagonal blocks are minus sums of the off-diagonal ones).
    width = int(np.diff(H.indptr).max())
    for axis in range(3):
        t = np.zeros(dim)
        t[axis::3] = 1.0 / np.sqrt(dim // 3)
        assert np.linalg.norm(H @ t) <= 2.0 * np.sqrt(3.0) * width * EPS * norm
    if dim <= DENSE_MAX_ROWS:
        low = _dense_zero_modes(H)
        m = fh.modes(q, n_modes=1, solver="dense")
        assert m.eigenvalues[0] == pytest.approx(low, rel=1e-9)
    else:
        m = fh.modes(q, n_modes=1, solver="sparse", tol=tol)
        low = float(m.eigenvalues[0])
        assert m.residual[0] <= 1e-3 * low  # an eigenvalue of H within 0.1% of `low`
        if inertia:
            shift = 0.999 * (low - m.residual[0])
            assert shift > GAP * tau and _count_below(H, shift) == 3
    assert m.n_zero_modes_excluded == 3
    assert low > GAP * tau, f"lowest nontrivial {low:.3e} vs tau {tau:.3e}"
    return {"tau": tau, "lowest": low, "rows": dim}


def test_zero_mode_check_can_fail():
    """The zero-mode checks reject an extra zero mode and a negative eigenvalue."""
    h4 = fh.hessian(fh.fcc(1))  # 3 zero modes, the rest at 7.98
    two = sp.block_diag([h4, h4], format="csr")  # two uncoupled cells: 6 zero modes
    with pytest.raises(AssertionError):
        _dense_zero_modes(two)
    assert _count_below(h4, 1.0) == 3 and _count_below(two, 1.0) == 6
    unstable = fh.hessian(fh.random_packing(60, 0.6, seed=2))  # not minimised
    with pytest.raises(AssertionError, match="negative eigenvalue"):
        _dense_zero_modes(unstable)
    assert _count_below(unstable, -ZERO_TOL * _norm_inf(unstable)) > 0


def test_one_vacancy_in_16384():
    """Zero modes at full size: the lowest mode by sparse shift-invert Lanczos (CHOLMOD,
    ~6 s; k = 1 and tol = 1e-6, ample for a gap of 1e7 tau) without the inertia count (a
    SuperLU factor of the 49,149-row Hessian would take far longer than the CI budget)."""
    p = _vacancies(16, 1.0 / 16384.0, seed=11)
    assert p.n == 16383
    res = fh.minimize(p, method="cg", ftol=1e-10)
    _check_relaxed(res, 1e-10)
    c = fh.contacts(res.packing)
    # The 12 neighbours of the hole lose one contact each; nobody else changes, none rattles.
    assert c.size == 6 * 16384 - 12
    assert np.count_nonzero(c.z == 11) == 12 and np.count_nonzero(c.z == 12) == p.n - 12
    assert c.n_rattlers == 0
    assert c.z_mean == pytest.approx(2.0 * (6 * 16384 - 12) / 16383, rel=1e-15)
    assert res.small_overlaps == 0
    zm = _check_zero_modes(res.packing, inertia=False, tol=1e-6)
    # One vacancy barely moves the crystal's lowest mode (the acoustic branch at q_min).
    assert zm["lowest"] == pytest.approx(relative.fcc_reference(PHI).omega_min ** 2, rel=1e-2)


def test_forty_percent_removed():
    p = _vacancies(8, 0.40, seed=5)
    res = fh.minimize(p, method="lbfgs", ftol=1e-10)
    ev = _check_relaxed(res, 1e-10)
    c = fh.contacts(res.packing)
    assert c.size == ev["contacts"] == res.contacts
    n_nr = p.n - c.n_rattlers
    assert n_nr > 0.5 * p.n  # still a rigid network at phi = 0.742
    # Rigidity of the backbone: at least the isostatic count d (N_nr - 1) + 1.
    assert np.count_nonzero(c.backbone) >= 3 * (n_nr - 1) + 1
    assert 6.0 <= c.z_mean < 12.0
    assert np.all(c.z[c.rattlers] < 4) or c.n_rattlers == 0
    assert res.pressure > 0.0
    _check_zero_modes(res.packing)


@pytest.mark.parametrize("fraction, shrink", [(0.5, 0.10), (0.5, 0.50)])
def test_half_the_particles_shrunk(fraction, shrink):
    """Protocol (ii) beyond C12: half the particles shrunk by 10%, and by 50% (size ratio 2,
    which tests the cell list with strong polydispersity)."""
    p = fh.fcc(8, phi=PHI)
    rng = np.random.default_rng(3)
    radii = p.radii.copy()
    radii[rng.choice(p.n, round(fraction * p.n), replace=False)] *= 1.0 - shrink
    p = fh.Packing(p.positions, radii, p.box).with_phi(PHI)
    res = fh.minimize(p, method="lbfgs", ftol=1e-10)
    _check_relaxed(res, 1e-10)
    c = fh.contacts(res.packing)
    i, j, r, dij = _pairs_numpy(res.packing)
    # No contact missed or invented by the cell list: the same pairs, the same overlaps.
    ours = sorted(zip(np.minimum(c.i, c.j).tolist(), np.maximum(c.i, c.j).tolist()))
    assert ours == sorted(zip(i.tolist(), j.tolist()))
    assert np.sort(c.overlap) == pytest.approx(np.sort(dij - r), abs=1e-14)
    n_nr = p.n - c.n_rattlers
    assert np.count_nonzero(c.backbone) >= 3 * (n_nr - 1) + 1
    assert res.small_overlaps <= 0.001 * c.size
    _check_zero_modes(res.packing)


def test_just_above_jamming_contact_count_is_exact():
    """phi_J + 1e-5 (pressure ~1e-5 .. 1e-6): every backbone contact overlaps by far more
    than round-off, an independent NumPy pair count finds the same contacts, and the backbone
    is (nearly) isostatic."""
    res = jammed(256, delta_phi=1e-5, seed=1)
    q = res.packing
    assert res.minimization.converged
    assert res.params["seed"] == 1
    assert res.delta_phi == pytest.approx(1e-5, rel=1e-6)
    assert 0.0 < res.pressure < 1e-4
    lo, hi = res.phi_j_bracket
    assert 0.60 < lo < res.phi_j < hi < 0.66 and hi - lo <= 1e-7
    ev = _check_relaxed(res.minimization, res.params["ftol"])
    c = fh.contacts(q)
    i, j, r, dij = _pairs_numpy(q)
    assert i.size == c.size == ev["contacts"]
    roundoff = EPS * q.box.max()
    b = c.backbone
    assert c.overlap[b].min() > 1e5 * roundoff
    # No pair sits within 1e3 round-off of touching unless it belongs to a rattler.
    near = np.abs(dij - r) < 1e3 * roundoff
    assert np.all(c.rattlers[i[near]] | c.rattlers[j[near]])
    n_nr = q.n - c.n_rattlers
    isostatic = 3 * (n_nr - 1) + 1
    assert isostatic <= np.count_nonzero(b) <= isostatic + 0.05 * n_nr
    assert c.z_mean == pytest.approx(6.0, abs=0.1)
    # Nearly isostatic yet rigid: the lowest modes are soft (~1e-4) but far above tau (~3e-9).
    _check_zero_modes(q)


@pytest.mark.parametrize("method", ["fire", "cg", "lbfgs", "newton"])
def test_a_hair_below_jamming_stops_at_round_off(method):
    """Unjammed near phi_J, the last overlaps relax towards nothing without opening, and the
    relative test max |F_i| <= ftol <F> never holds (<F> shrinks with the forces). The run
    ends once max |F_i| is the round-off of a contact force, 2 k eps X (X the box's longest
    side, the coordinate scale here), converged as "round_off", long before max_steps; a
    jammed packing from the same kind of start still ends on the relative test."""
    start = fh.random_packing(128, 0.61, seed=1)
    r = fh.minimize(start, method, max_steps=20_000)
    floor = 2.0 * EPS * max(start.box.max(), np.abs(start.positions).max())
    assert (r.converged, r.stopped_by) == (True, "round_off")
    assert r.steps < 5_000
    assert r.max_force <= floor
    assert np.linalg.norm(fh.forces(r.packing), axis=1).max() <= floor
    assert r.energy / start.n < 1e-28  # overlaps of ~1e-15 d0 or less: no solid
    assert fh.pressure(r.packing) < 1e-12  # eight orders below the jammed one below

    jammed_start = fh.random_packing(128, 0.64, seed=0)
    r = fh.minimize(jammed_start, method, max_steps=20_000)
    assert (r.converged, r.stopped_by) == (True, "force")
    assert r.max_force <= 1e-10 * r.mean_contact_force and fh.pressure(r.packing) > 1e-4


def test_a_quench_a_hair_below_jamming_stops_at_round_off():
    """The damped MD quench has the same trap, with a floor of its own: each step rounds
    the positions again, so its forces jiggle at one to two times the minimisers' floor and
    its static test never holds. It ends once max |F_i| <= 4 * 2 k eps X with K / N at most
    that floor squared over k, converged as "round_off", and so does a quench finished by
    a minimiser; a jammed packing still ends on the static test."""
    start = fh.random_packing(128, 0.61, seed=1)
    floor = 4 * 2.0 * EPS * max(start.box.max(), np.abs(start.positions).max())
    r = fh.minimize(start, "md", max_steps=200_000)
    assert (r.converged, r.stopped_by) == (True, "round_off")
    assert r.steps < 50_000
    assert r.max_force <= floor
    assert np.linalg.norm(fh.forces(r.packing), axis=1).max() <= floor
    assert r.extra["kinetic"] <= floor**2 * start.n
    # E ~ F^2 / k per contact: the minimisers' bound times the floor's factor squared.
    assert r.energy / start.n < 16e-28 and fh.pressure(r.packing) < 1e-12

    finished = fh.minimize(start, "md", max_steps=200_000, finish="cg", settle_ftol=1e-3)
    assert finished.converged and finished.stopped_by == "round_off"
    assert finished.energy / start.n < 16e-28

    r = fh.minimize(fh.random_packing(128, 0.64, seed=0), "md", max_steps=200_000)
    assert (r.converged, r.stopped_by) == (True, "static")
    assert r.max_force <= 1e-10 * r.mean_contact_force and fh.pressure(r.packing) > 1e-4


def test_jammed_at_a_target_pressure():
    res = jammed(256, pressure=1e-6, seed=2)
    assert res.pressure == pytest.approx(1e-6, rel=0.05)
    assert res.pressure == pytest.approx(fh.pressure(res.packing), rel=1e-9)
    assert 0.0 < res.delta_phi < 1e-4
    _check_zero_modes(res.packing)
    # Reproducible: the seed fixes everything.
    again = jammed(256, pressure=1e-6, seed=2)
    assert again.phi_j == res.phi_j
    assert np.array_equal(again.packing.positions, res.packing.positions)


def test_jammed_rejects_bad_input():
    with pytest.raises(ValueError, match="exactly one"):
        jammed(64, seed=0)
    with pytest.raises(ValueError, match="exactly one"):
        jammed(64, pressure=1e-6, delta_phi=1e-5, seed=0)
    with pytest.raises(ValueError, match="delta_phi"):
        jammed(64, delta_phi=-1.0, seed=0)
    with pytest.raises(ValueError, match="method"):
        jammed(64, delta_phi=1e-4, seed=0, method="newton")


def test_phi_09():
    """Deep compression: the fcc values hold analytically (no second neighbours at 0.9),
    and a random packing at 0.9 relaxes without NaN to a force-balanced, highly coordinated
    state."""
    f = fh.fcc(2, phi=0.9)
    a = (fh.PHI_FCC / 0.9) ** (1.0 / 3.0)
    assert a * np.sqrt(2.0) > 1.0  # second neighbours do not touch
    assert fh.energy(f) / f.n == pytest.approx(6.0 * (1.0 - a) ** 2, rel=1e-12)
    assert fh.pressure(f) == pytest.approx(2.0 * np.sqrt(2.0) * 2.0 * (1.0 - a) / a**2, rel=1e-12)
    _check_zero_modes(f)
    p = fh.random_packing(500, 0.9, seed=4)
    res = fh.minimize(p, method="lbfgs", ftol=1e-10)
    _check_relaxed(res, 1e-10)
    c = fh.contacts(res.packing)
    assert c.n_rattlers == 0 and c.z_mean > 9.0
    assert res.energy < fh.energy(p)
    _check_zero_modes(res.packing)


def test_one_fcc_cell():
    """N = 4: each particle touches 12 images of the other three; a perturbed cell relaxes
    back to the exact fcc energy and pressure."""
    p = fh.fcc(1, phi=PHI)
    c = fh.contacts(p)
    assert p.n == 4 and c.size == 24 and np.all(c.z == 12)
    _check_zero_modes(p)
    a = (fh.PHI_FCC / PHI) ** (1.0 / 3.0)
    e_exact = 6.0 * (1.0 - a) ** 2
    x = p.positions + np.random.default_rng(0).normal(scale=0.01, size=(4, 3))
    for method in ("fire", "cg", "lbfgs"):
        res = fh.minimize(p.with_positions(x), method=method, ftol=1e-12)
        _check_relaxed(res, 1e-12)
        assert res.energy / 4 == pytest.approx(e_exact, rel=1e-10)
        assert res.pressure == pytest.approx(2.0 * np.sqrt(2.0) * 2.0 * (1.0 - a) / a**2, rel=1e-10)
        assert np.all(fh.contacts(res.packing).z == 12)
        _check_zero_modes(res.packing)


def test_overlap_1e9_dimer_is_exact():
    """Two spheres along x at r = 1 - 1e-9: r and d - r are exact in double precision here
    (Sterbenz), so E = k delta^2 and F = 2 k delta keep full relative precision."""
    xi, xj = 1.0, 2.0 - 1e-9
    p = fh.Packing([[xi, 1.0, 1.0], [xj, 1.0, 1.0]], [0.5, 0.5], [10.0, 10.0, 10.0])
    delta = float(1 - (Fraction(xj) - Fraction(xi)))  # exact overlap of the stored doubles
    assert delta == pytest.approx(1e-9, rel=1e-6)
    ev = fh.evaluate(p)
    assert ev["energy"] == pytest.approx(delta**2, rel=4 * EPS)
    assert ev["forces"][1, 0] == pytest.approx(2.0 * delta, rel=4 * EPS)
    assert ev["forces"][0, 0] == -ev["forces"][1, 0]
    assert np.all(ev["forces"][:, 1:] == 0.0)
    c = fh.contacts(p)
    assert c.size == 1 and c.overlap[0] == pytest.approx(delta, rel=4 * EPS)


@pytest.mark.parametrize("cells", [2, 5])
def test_overlap_1e9_fcc_keeps_relative_precision(cells):
    """fcc with every overlap 1e-9 d: energy, contact forces and pressure against the
    analytic values, to the precision double positions allow (eps X / delta, X the
    coordinate scale), and the forces balance to that precision."""
    a = 1.0 - 1e-9
    phi = fh.PHI_FCC / a**3
    p = fh.fcc(cells, phi=phi)
    delta = 1.0 - (fh.PHI_FCC / phi) ** (1.0 / 3.0)
    bound = 10 * EPS * p.box.max() / delta  # ~1e-5 relative, the representation limit
    assert bound < 1e-4
    ev = fh.evaluate(p)
    assert ev["contacts"] == 6 * p.n
    assert ev["energy"] / p.n == pytest.approx(6.0 * delta**2, rel=2 * bound)
    c = fh.contacts(p)
    assert np.all(np.abs(c.force / (2.0 * delta) - 1.0) < bound)
    assert fh.pressure(p) == pytest.approx(2.0 * np.sqrt(2.0) * 2.0 * delta / a**2, rel=bound)
    assert np.linalg.norm(ev["forces"], axis=1).max() < bound * 2.0 * delta * 12
    # An equilibrium by symmetry: the springs (V'' = 2) give a rigid lattice whatever the
    # (tiny) overlap, so the zero modes are the 3 translations only.
    _check_zero_modes(p)


@pytest.mark.slow
def test_256000_within_memory():
    """N = 256,000 (fcc 40^3 cells, 6% vacancies): minimised with peak memory well under
    2 kB per particle above what the process held before.

    No zero-mode check at this size: a shift-invert factor of the ~720,000-row Hessian would
    hold ~1.6e9 nonzeros (the 49,149-row one holds 4.5e7, fill ~ N^(4/3)), ~13 GB and many
    minutes, against this test's memory bound; the zero modes are checked at N = 16,384
    (test_one_vacancy_in_16384) and below."""
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    p = _vacancies(40, 0.06, seed=7)
    assert p.n == 256_000 - round(0.06 * 256_000)
    res = fh.minimize(p, method="cg", ftol=1e-10)
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    _check_relaxed(res, 1e-10)
    c = fh.contacts(res.packing)
    assert c.size == res.contacts
    n_nr = p.n - c.n_rattlers
    assert np.count_nonzero(c.backbone) >= 3 * (n_nr - 1) + 1
    assert 6.0 < c.z_mean < 12.0
    assert (after - before) / p.n < 2048
