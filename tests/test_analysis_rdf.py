"""g(r): ideal gas, fcc shells, and the cell list against a NumPy brute force."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet import analysis


def _pair_distances(p, keep=None):
    x = p.positions if keep is None else p.positions[keep]
    d = x[:, None, :] - x[None, :, :]
    d -= p.box * np.round(d / p.box)
    a, b = np.triu_indices(len(x), 1)
    return np.linalg.norm(d[a, b], axis=1)


def test_ideal_gas_is_one_within_noise():
    p = fh.random_packing(3000, 0.3, seed=7)
    out = analysis.radial_distribution(p, r_max=4.0, nbins=40)
    g, counts = out["g_r"], out["pair_counts"]
    # Poisson error of each bin: g / sqrt(counts). Every bin within 5 sigma, the mean of
    # g over bins beyond r = 1 within 1%.
    sel = out["r_centres"] > 0.5
    sigma = 1.0 / np.sqrt(np.maximum(counts[sel], 1))
    assert np.all(np.abs(g[sel] - 1.0) < 5 * sigma)
    assert np.mean(g[out["r_centres"] > 1.0]) == pytest.approx(1.0, abs=0.01)


def test_fcc_peaks_at_the_shell_distances():
    p = fh.fcc(4)  # L / 2 = 2.83 > sqrt(6) a
    out = analysis.radial_distribution(p, r_max=2.6, nbins=520)
    a = (fh.PHI_FCC / 0.742) ** (1 / 3)
    shells = a * np.sqrt([1, 2, 3, 4, 5, 6])
    multiplicity = [12, 6, 24, 12, 24, 8]
    nz = np.flatnonzero(out["pair_counts"])
    assert nz.size == len(shells)
    edges = out["r_edges"]
    for b, r, m in zip(nz, shells, multiplicity):
        assert edges[b] <= r < edges[b + 1]
        assert out["pair_counts"][b] == m * p.n // 2


@pytest.mark.parametrize("n, cells_small", [(400, False), (40, True)])
def test_counts_match_brute_force(n, cells_small):
    # 40 particles at phi 0.5: box ~3.4, r_max = L/2 gives < 3 cells: the direct branch.
    p = fh.random_packing(n, 0.5, seed=3)
    r_max = 0.5 * p.box.min() if cells_small else 2.5
    keep = np.random.default_rng(1).random(n) < 0.8
    out = analysis.radial_distribution(p, r_max=r_max, nbins=50, keep=keep)
    ref, _ = np.histogram(_pair_distances(p, keep), bins=out["r_edges"])
    np.testing.assert_array_equal(out["pair_counts"], ref)
    assert out["n_used"] == keep.sum()


def test_bad_input():
    p = fh.fcc(2)
    with pytest.raises(ValueError, match="r_max"):
        analysis.radial_distribution(p, r_max=0.6 * p.box.min())
    with pytest.raises(ValueError, match="periodic"):
        analysis.radial_distribution(fh.Packing(p.positions, p.radii, p.box, (True, True, False)))
    with pytest.raises(ValueError, match="keep"):
        analysis.radial_distribution(p, keep=np.ones(3, bool))
