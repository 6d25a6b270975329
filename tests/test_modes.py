"""Vibrational modes: the fcc dispersion, zero modes, sparse against dense, D(omega), Fig. 10."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import forcehet as fh
from forcehet.vibrations import relative
from forcehet.vibrations.normal_modes import hessian, modes

PHI = 0.742
PHI_FCC = np.sqrt(2.0) * np.pi / 6.0


def _jammed(n=250, phi=0.70, seed=7):
    """A minimised bidisperse (radii 0.5 and 0.7) periodic packing."""
    rng = np.random.default_rng(seed)
    radii = np.where(rng.random(n) < 0.5, 0.5, 0.7)
    p = fh.random_packing(n, phi, seed=seed, radii=radii)
    return fh.minimize(p, "cg", force_tol=1e-13).packing


def _fcc_branches(cells, phi=PHI):
    """Every omega^2 of the nearest-neighbour fcc lattice in a periodic box of `cells` cubic
    cells: eigenvalues of D(q) = sum_12 [V'' n n^T + (V'/a)(I - n n^T)] (1 - cos q.r) over
    the 4 cells^3 distinct wave vectors q = 2 pi m / L. m over {0..2 cells - 1}^3 meets each
    class modulo the reciprocal (bcc) lattice exactly twice (m and m + cells (1, 1, 1))."""
    a = (PHI_FCC / phi) ** (1.0 / 3.0)
    dv = -2.0 * (1.0 - a)  # V'(a) = -F < 0: compressed
    nbrs = [v for v in itertools.product((-1, 0, 1), repeat=3) if np.count_nonzero(v) == 2]
    r = np.array(nbrs, float) * a / np.sqrt(2.0)
    L = cells * a * np.sqrt(2.0)
    lam = []
    for m in itertools.product(range(2 * cells), repeat=3):
        q = 2.0 * np.pi * np.array(m) / L
        D = np.zeros((3, 3))
        for rv in r:
            n = rv / a
            K = 2.0 * np.outer(n, n) + dv / a * (np.eye(3) - np.outer(n, n))
            D += K * (1.0 - np.cos(q @ rv))
        lam.extend(np.linalg.eigvalsh(D))
    return np.sort(lam)[::2]


@pytest.mark.parametrize("cells", [1, 2, 3])
def test_fcc_dense_spectrum_is_the_nearest_neighbour_dispersion(cells):
    branches = _fcc_branches(cells)
    assert branches.size == 12 * cells**3
    # The analytic spectrum has exactly 3 zeros (q = 0): the translations.
    assert np.all(np.abs(branches[:3]) < 1e-12) and branches[3] > 1e-2
    m = modes(fh.fcc(cells), n_modes=None)
    assert m.solver == "dense" and m.n_zero_modes_excluded == 3
    np.testing.assert_allclose(m.eigenvalues, branches[3:], rtol=1e-10, atol=1e-12)


def test_fcc_frequencies_equal_the_dense_spectrum():
    w = relative.fcc_frequencies(PHI, cells=3)
    m = modes(fh.fcc(3), n_modes=None)
    np.testing.assert_allclose(w, m.frequencies, rtol=1e-10)
    assert relative.fcc_frequencies(PHI, cells=16).size == 3 * 16384 - 3


def test_fcc_lowest_modes_at_the_smallest_wave_vectors():
    # 4 cells: the lowest branch at the box's smallest wave vectors, and the tension term
    # lowers it (V'/a < 0): without it the frequencies would be higher.
    m = modes(fh.fcc(4), n_modes=12, solver="dense")
    ref = relative.fcc_reference(PHI, cells=4)
    assert m.lowest_frequency == pytest.approx(ref.omega_min, rel=1e-10)
    assert np.linalg.norm(ref.q_min) == pytest.approx(
        2.0 * np.pi * np.sqrt(2.0) / (4 * ref.a * np.sqrt(2.0)), rel=1e-12
    )
    q = np.array(ref.q_min)
    nbrs = [v for v in itertools.product((-1, 0, 1), repeat=3) if np.count_nonzero(v) == 2]
    n = np.array(nbrs, float) / np.sqrt(2.0)
    springs_only = sum(2.0 * np.outer(v, v) * (1.0 - np.cos(ref.a * q @ v)) for v in n)
    assert m.eigenvalues[0] < np.linalg.eigvalsh(springs_only)[0] * (1.0 - 1e-4)
    branches = _fcc_branches(4)
    np.testing.assert_allclose(m.eigenvalues, branches[3:15], rtol=1e-10)


def test_fcc_reference_values_of_physics_md():
    ref = relative.fcc_reference(PHI)
    assert ref.a == pytest.approx(0.9993169143, abs=1e-10)
    assert ref.overlap == pytest.approx(6.8308568532e-4, rel=1e-9)
    assert ref.force == pytest.approx(1.3661713706e-3, rel=1e-9)
    assert ref.epsilon == pytest.approx(2.7996363209e-6, rel=1e-9)
    assert ref.pressure == pytest.approx(3.8694006206e-3, rel=1e-9)
    # And they are what the engine measures on the crystal.
    p = fh.fcc(3)
    assert fh.pressure(p) == pytest.approx(ref.pressure, rel=1e-9)
    assert fh.energy(p) / p.n == pytest.approx(ref.epsilon, rel=1e-9)
    rel = relative.relative_to_fcc(ref.omega_min, fh.pressure(p), fh.energy(p) / p.n, phi=PHI)
    assert abs(rel["omega"]) < 1e-14 and abs(rel["p"]) < 1e-8 and abs(rel["epsilon"]) < 1e-8


def test_exactly_three_zero_modes_without_rattlers():
    p = _jammed()
    H, kept = hessian(p, return_kept=True)
    lam = np.linalg.eigvalsh(H.toarray())
    bound = abs(H).sum(axis=1).max()
    assert np.count_nonzero(np.abs(lam) < 1e-10 * bound) == 3
    assert lam[3] > 1e-4 * bound  # the first vibration is far from zero
    m = modes(p, n_modes=10)
    assert m.n_zero_modes_excluded == 3
    np.testing.assert_array_equal(m.kept, kept)
    np.testing.assert_allclose(m.eigenvalues, lam[3:13], rtol=1e-9)


def test_rattlers_kept_give_documented_extra_zero_modes():
    p = _jammed()
    c = fh.contacts(p)
    assert c.n_rattlers > 0 and np.all(c.z[c.rattlers] == 0)  # free rattlers here
    m = modes(p, n_modes=60, remove_rattlers=False, solver="dense")
    assert m.n_rows == 3 * p.n
    assert m.n_zero_modes_excluded == 3 + 3 * c.n_rattlers
    # The rattler zero modes take places among the k lowest: fewer frequencies come back.
    assert len(m) == 60 - 3 * c.n_rattlers
    ref = modes(p, n_modes=60)
    np.testing.assert_allclose(m.eigenvalues, ref.eigenvalues[: len(m)], rtol=1e-9)


@pytest.mark.parametrize("factorization", ["ldlt", "cholmod"])
@pytest.mark.parametrize("ordering", ["amd", "metis"])
def test_sparse_equals_dense_and_residuals_are_small(factorization, ordering):
    if not fh._core.have_cholmod and (factorization == "cholmod" or ordering == "metis"):
        pytest.skip("built without CHOLMOD")
    p = _jammed(seed=3)
    H = hessian(p)
    dense = modes(p, n_modes=12, eigenvectors=True, solver="dense")
    sparse = modes(
        p,
        n_modes=12,
        eigenvectors=True,
        solver="sparse",
        factorization=factorization,
        ordering=ordering,
    )
    assert sparse.factorization == f"{factorization}-{ordering}"
    np.testing.assert_allclose(sparse.eigenvalues, dense.eigenvalues, rtol=1e-9)
    for m in (dense, sparse):
        U = m.eigenvectors
        np.testing.assert_allclose(U.T @ U, np.eye(12), atol=1e-9)
        res = np.linalg.norm(H @ U - U * m.eigenvalues, axis=0)
        assert np.all(res < 1e-9 * m.eigenvalues)
        np.testing.assert_allclose(m.residual, res, rtol=1e-6, atol=1e-14)
        # Independent participation ratio, and orthogonal to the translations.
        a2 = U[0::3] ** 2 + U[1::3] ** 2 + U[2::3] ** 2
        pr = 1.0 / (a2.shape[0] * (a2**2).sum(axis=0))
        np.testing.assert_allclose(m.participation_ratio, pr, rtol=1e-10)
        assert np.abs(U.reshape(-1, 3, 12).sum(axis=0)).max() < 1e-8
    # Non-degenerate modes: the same vectors up to sign.
    overlap = np.abs(np.sum(dense.eigenvectors * sparse.eigenvectors, axis=0))
    np.testing.assert_allclose(overlap, 1.0, atol=1e-6)


def test_density_of_states_normalisation():
    p = _jammed(seed=3)
    m = modes(p, n_modes=None)
    assert len(m) == m.n_rows - 3
    centres, D = m.density_of_states(bins=40)
    width = centres[1] - centres[0]
    assert np.sum(D) * width == pytest.approx((m.n_rows - 3) / m.n_rows, rel=1e-12)
    low = modes(p, n_modes=30)
    c2, D2 = low.density_of_states(bins=np.linspace(0.0, low.frequencies[-1] + 1e-9, 11))
    assert np.sum(D2) * (c2[1] - c2[0]) == pytest.approx(30 / m.n_rows, rel=1e-12)
    counts, _ = np.histogram(m.frequencies, bins=np.linspace(0.0, low.frequencies[-1] + 1e-9, 11))
    np.testing.assert_allclose(D2 * m.n_rows * (c2[1] - c2[0]), counts, rtol=1e-12)


def test_bad_input_raises_value_error():
    p = fh.fcc(2)
    for k in (0, -1, 3 * p.n, 3 * p.n + 5):
        with pytest.raises(ValueError, match="n_modes"):
            modes(p, n_modes=k)
    with pytest.raises(ValueError, match="n_modes must be at most"):
        modes(p, n_modes=3 * p.n - 2)  # allowed by N, but only 3N - 3 modes are not translations
    with pytest.raises(ValueError, match="no contacts"):
        modes(fh.fcc(2, phi=0.5), n_modes=3)
    with pytest.raises(ValueError, match="solver"):
        modes(p, n_modes=3, solver="lapack")
    with pytest.raises(ValueError, match="sigma"):
        modes(p, n_modes=3, solver="sparse", sigma=0.5)
    with pytest.raises(ValueError, match="sparse"):
        modes(p, n_modes=None, solver="sparse")


def test_unstable_packing_is_refused():
    # Random positions, not minimised: the Hessian has negative eigenvalues.
    p = fh.random_packing(60, 0.6, seed=2)
    with pytest.raises(RuntimeError, match="energy minimum"):
        modes(p, n_modes=5, solver="dense")
    with pytest.raises(RuntimeError, match="energy minimum"):
        modes(p, n_modes=5, solver="sparse", factorization="ldlt", ordering="amd")


def test_power_law_fit_and_relative_values():
    x = np.array([0.1, 0.2, 0.4, 0.8])
    fit = relative.power_law_fit(x, -3.0 * x**2, 2)
    assert fit.amplitude == pytest.approx(3.0, rel=1e-12) and fit.exponent == 2
    np.testing.assert_allclose(fit(x), 3.0 * x**2, rtol=1e-12)
    noisy = 0.5 * x * np.array([1.1, 0.9, 1.05, 0.95])
    assert relative.power_law_fit(x, noisy, 1).amplitude == pytest.approx(
        0.5 * np.exp(np.mean(np.log([1.1, 0.9, 1.05, 0.95]))), rel=1e-12
    )
    with pytest.raises(ValueError):
        relative.power_law_fit(x, x[:2], 1)
    ref = relative.fcc_reference(PHI)
    out = relative.relative_to_fcc(omega_min=[0.5 * ref.omega_min], phi=PHI)
    assert set(out) == {"omega"} and out["omega"][0] == pytest.approx(-0.5)
    with pytest.raises(ValueError, match="phi"):
        relative.fcc_reference(0.7)  # below PHI_FCC: no contacts


@pytest.mark.slow
def test_fcc_16_cells_sparse_lowest_mode_is_the_reference():
    p = fh.fcc(16)
    m = modes(p, n_modes=4, solver="sparse")
    assert m.lowest_frequency == pytest.approx(relative.fcc_reference(PHI).omega_min, rel=1e-8)


def test_relative_quantities_of_the_crystal_are_zero():
    # fcc(4) against the reference crystal of the same box: every Delta vanishes.
    q = relative.relative_quantities(fh.fcc(4), cells=4, solver="dense")
    assert q["delta_z"] == 0.0 and q["rattler_fraction"] == 0.0
    for key in ("d_omega", "d_p", "d_epsilon"):
        assert abs(q[key]) < 1e-8
    # Against the study's 16-cell box the 4-cell crystal's lowest mode is higher (about 4x:
    # the acoustic branch at a 4x larger wave vector, less dispersion).
    q16 = relative.relative_quantities(fh.fcc(4), solver="dense")
    ratio = relative.fcc_reference(PHI, cells=4).omega_min / relative.fcc_reference(PHI).omega_min
    assert q16["d_omega"] == pytest.approx(ratio - 1.0, rel=1e-10)
    assert 2.8 < q16["d_omega"] < 3.0
