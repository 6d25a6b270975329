"""The sparse Hessian: finite differences of the forces, the exact fcc blocks, rattlers, input."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import forcehet as fh
from forcehet.vibrations.normal_modes import hessian

PHI_FCC = np.sqrt(2.0) * np.pi / 6.0


def _jammed(n=120, phi=0.70, seed=5):
    """A minimised bidisperse (radii 0.5 and 0.7) periodic packing."""
    rng = np.random.default_rng(seed)
    radii = np.where(rng.random(n) < 0.5, 0.5, 0.7)
    p = fh.random_packing(n, phi, seed=seed, radii=radii)
    return fh.minimize(p, "cg", force_tol=1e-13).packing


def _fd_hessian(p, potential="harmonic", h=1e-6):
    """-dF/dx by central differences, one coordinate at a time (dense, 3N x 3N)."""
    x0 = p.positions.ravel()
    H = np.empty((x0.size, x0.size))
    for c in range(x0.size):
        xp, xm = x0.copy(), x0.copy()
        xp[c] += h
        xm[c] -= h
        fp = fh.forces(p.with_positions(xp.reshape(-1, 3)), fh.Model(potential)).ravel()
        fm = fh.forces(p.with_positions(xm.reshape(-1, 3)), fh.Model(potential)).ravel()
        H[:, c] = -(fp - fm) / (2.0 * h)
    return H


@pytest.mark.parametrize("potential", ["harmonic", "hertzian"])
def test_random_polydisperse_packing_matches_finite_differences(potential):
    # Not minimised: large overlaps and tensions of both signs of V'/r relevance.
    rng = np.random.default_rng(11)
    radii = rng.uniform(0.4, 0.6, 40)
    p = fh.random_packing(40, 0.55, seed=11, radii=radii)
    H = hessian(p, fh.Model(potential), remove_rattlers=False)
    assert isinstance(H, sp.csr_matrix) and H.shape == (120, 120)
    ref = _fd_hessian(p, potential)
    scale = np.abs(ref).max()
    assert np.abs(H.toarray() - ref).max() < 1e-7 * scale


def test_jammed_packing_matches_finite_differences_on_the_backbone():
    p = _jammed()
    H, kept = hessian(p, return_kept=True)
    c = fh.contacts(p)
    np.testing.assert_array_equal(kept, ~c.rattlers)
    assert H.shape == (3 * kept.sum(),) * 2
    # Rattlers go with their contacts: the backbone alone is a packing without rattlers.
    ref = _fd_hessian(p.subset(kept))
    assert np.abs(H.toarray() - ref).max() < 1e-7 * np.abs(ref).max()


def test_symmetric_and_translation_invariant():
    p = _jammed(seed=9)
    H = hessian(p)
    assert abs(H - H.T).max() == 0.0
    n = H.shape[0] // 3
    for c in range(3):
        t = np.zeros(H.shape[0])
        t[c::3] = 1.0 / np.sqrt(n)
        assert np.linalg.norm(H @ t) < 1e-13 * abs(H).max()


@pytest.mark.parametrize("cells", [1, 2, 3])
def test_fcc_blocks_are_exact(cells):
    # 12 neighbours at distance a, sum of n n^T over them = 4 I (each axis: 8 of 12 have
    # n_x^2 = 1/2). Diagonal block = 4 V'' + 8 V'/a; with one cell the 12 neighbours are
    # images of the other 3 particles, 4 images each, and the blocks add up.
    a = (PHI_FCC / 0.742) ** (1.0 / 3.0)
    assert a == pytest.approx(0.9993169143, abs=1e-10)
    force = 2.0 * (1.0 - a)
    H = hessian(fh.fcc(cells)).toarray()
    n = H.shape[0] // 3
    diag = np.array([H[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] for i in range(n)])
    expected = (4.0 * 2.0 + 8.0 * (-force) / a) * np.eye(3)
    np.testing.assert_allclose(diag, np.broadcast_to(expected, diag.shape), atol=1e-12)
    # Every row couples to exactly 12 neighbour images: off-diagonal blocks sum to -diag.
    off = H.reshape(n, 3, n, 3).sum(axis=2) - diag
    np.testing.assert_allclose(off, -diag, atol=1e-12)


def test_no_contacts_and_bad_input_raise_value_error():
    dilute = fh.fcc(2, phi=0.5)  # a > d: no contacts
    with pytest.raises(ValueError, match="no contacts"):
        hessian(dilute)
    p = fh.fcc(1)
    with pytest.raises(TypeError, match="model"):
        hessian(p, "lennard-jones")
    with pytest.raises(ValueError, match="external terms"):
        hessian(p, fh.Model(gravity=1.0, base_z=0.0))


def test_every_particle_rattling_is_an_error():
    # Two overlapping spheres in a big box: each has 1 contact, both are rattlers.
    p = fh.Packing([[1.0, 1.0, 1.0], [1.9, 1.0, 1.0]], [0.5, 0.5], [10.0, 10.0, 10.0])
    with pytest.raises(ValueError, match="rattler"):
        hessian(p)
    H = hessian(p, remove_rattlers=False).toarray()
    # One contact along x, V'' = 2, V' = -0.2, r = 0.9: K = diag(2, -0.2/0.9, -0.2/0.9).
    K = np.diag([2.0, -0.2 / 0.9, -0.2 / 0.9])
    np.testing.assert_allclose(H, np.block([[K, -K], [-K, K]]), atol=1e-12)
