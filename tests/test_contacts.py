"""Contacts, coordination and iterative rattler removal against NumPy references.

The rattler reference below removes, in synchronous sweeps until nothing changes, every
kept particle with fewer than 4 contacts among the kept ones; its result is the largest set
in which every particle has >= 4 contacts inside the set (the 4-core of the contact graph),
which is the fixed point the core's queue-based removal must reach.
"""

from __future__ import annotations

import numpy as np
import pytest

import forcehet
from forcehet import Packing, _core


def rattlers_by_sweeps(i, j, n, min_contacts=4):
    """(mask, sweeps): rattler mask and the number of sweeps that removed someone."""
    i, j = np.asarray(i), np.asarray(j)
    kept = np.ones(n, bool)
    sweeps = 0
    while True:
        alive = kept[i] & kept[j]
        z = np.bincount(i[alive], minlength=n) + np.bincount(j[alive], minlength=n)
        drop = kept & (z < min_contacts)
        if not drop.any():
            return ~kept, sweeps
        kept &= ~drop
        sweeps += 1


def assert_fixed_point(mask, i, j, n, min_contacts=4):
    """Every kept particle has >= min_contacts kept partners, and no rattler could be put
    back: each has fewer than min_contacts partners among the kept ones plus itself."""
    kept = ~mask
    alive = kept[i] & kept[j]
    z = np.bincount(i[alive], minlength=n) + np.bincount(j[alive], minlength=n)
    assert np.all(z[kept] >= min_contacts)
    ref, _ = rattlers_by_sweeps(i, j, n, min_contacts)
    np.testing.assert_array_equal(mask, ref)


def tetrahelix(m, origin, scale=0.95):
    """Boerdijk-Coxeter helix of m unit spheres: sphere n touches n +- 1, 2, 3 only (edges
    scaled to `scale` < 1 so that they overlap; n +- 4 is 1.633 scale away)."""
    t = np.arccos(-2.0 / 3.0)
    r, h = 3.0 * np.sqrt(3.0) / 10.0, 1.0 / np.sqrt(10.0)
    n = np.arange(m)
    return origin + scale * np.stack([r * np.cos(n * t), r * np.sin(n * t), n * h], 1)


def bipyramid(origin):
    """Five spheres that all overlap one another (each has exactly 4 contacts): stable."""
    s = 0.9 / np.sqrt(3.0)
    ang = 2 * np.pi * np.arange(3) / 3
    ring = np.stack([s * np.cos(ang), s * np.sin(ang), np.zeros(3)], 1)
    return origin + np.vstack([ring, [[0, 0, 0.4], [0, 0, -0.4]]])


def chain_packing(m=10):
    x = np.vstack(
        [bipyramid(np.array([3.0, 3.0, 3.0])), tetrahelix(m, np.array([10.0, 10.0, 2.0]))]
    )
    return Packing(x, np.full(len(x), 0.5), np.full(3, 20.0))


def test_chain_becomes_rattlers_one_after_another():
    """A helix where only the two end spheres have < 4 contacts at first; each removal drops
    the next sphere below 4, so the whole chain goes, sweep after sweep. The bipyramid stays."""
    m = 10
    p = chain_packing(m)
    c = forcehet.contacts(p)
    z_helix = c.z[5:]
    np.testing.assert_array_equal(z_helix, [3, 4, 5] + [6] * (m - 6) + [5, 4, 3])
    np.testing.assert_array_equal(c.z[:5], 4)
    first_pass = c.z < 4
    assert first_pass.sum() == 2  # one sweep alone would find only the two ends
    mask, sweeps = rattlers_by_sweeps(c.i, c.j, p.n)
    np.testing.assert_array_equal(c.rattlers, mask)
    assert sweeps == 4  # ends, then inwards: (0, 9), (1, 8), (2, 7), then 3..6 at once
    expected = np.r_[np.zeros(5, bool), np.ones(m, bool)]
    np.testing.assert_array_equal(c.rattlers, expected)
    assert_fixed_point(c.rattlers, c.i, c.j, p.n)
    assert c.n_rattlers == m and c.rattler_fraction == m / p.n
    assert c.z_mean == 4.0  # the bipyramid: 10 contacts among 5 particles
    np.testing.assert_array_equal(c.z_backbone, np.r_[np.full(5, 4), np.zeros(m, int)])


def test_chain_of_the_core_function():
    """The same cascade on a contact graph given directly: K5 plus a chain c1..c6 where c_k
    touches c_(k+1), three nodes of K5 (or of the chain before it)."""
    edges = [(a, b) for a in range(5) for b in range(a + 1, 5)]
    chain = list(range(5, 11))
    prev = [0, 1, 2]
    for q in chain:
        edges += [(p_, q) for p_ in prev]  # three earlier contacts
        prev = [prev[1], prev[2], q]
    # c_k has 3 earlier contacts plus the later ones: the tip 3, the others more.
    i = np.array([e[0] for e in edges], dtype=np.int64)
    j = np.array([e[1] for e in edges], dtype=np.int64)
    mask = _core.rattlers(i, j, 11, 4)
    ref, sweeps = rattlers_by_sweeps(i, j, 11)
    assert sweeps >= 3
    np.testing.assert_array_equal(mask, ref)
    np.testing.assert_array_equal(mask, np.r_[np.zeros(5, bool), np.ones(6, bool)])
    # Reversed edge order and swapped ends give the same mask.
    np.testing.assert_array_equal(_core.rattlers(j[::-1].copy(), i[::-1].copy(), 11, 4), mask)
    # min_contacts = 0 keeps everyone; 3 keeps the whole graph (every node has >= 3).
    assert not _core.rattlers(i, j, 11, 0).any()
    assert not _core.rattlers(i, j, 11, 3).any()


def numpy_contacts(p: Packing):
    """(i, j, overlap) by minimum image (needs L > 2 reach), i < j."""
    x, radii, box = p.positions, p.radii, p.box
    assert np.all(box > 4 * radii.max())
    ii, jj = np.triu_indices(p.n, 1)
    d = x[jj] - x[ii]
    d -= box * np.round(d / box)
    r = np.linalg.norm(d, axis=1)
    h = radii[ii] + radii[jj] - r
    keep = h > 0
    return ii[keep], jj[keep], h[keep], d[keep]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_diluted_crystal_against_reference(seed):
    """fcc 4^3 cells with 55% of the particles removed at random: long cascades."""
    rng = np.random.default_rng(seed)
    full = forcehet.fcc(4)
    keep = rng.random(full.n) > 0.55
    p = full.subset(keep)
    c = forcehet.contacts(p)
    i, j, _, _ = numpy_contacts(p)
    assert c.size == i.size
    got = sorted(zip(np.minimum(c.i, c.j).tolist(), np.maximum(c.i, c.j).tolist()))
    assert got == sorted(zip(i.tolist(), j.tolist()))
    z = np.bincount(i, minlength=p.n) + np.bincount(j, minlength=p.n)
    np.testing.assert_array_equal(c.z, z)
    mask, sweeps = rattlers_by_sweeps(i, j, p.n)
    assert sweeps >= 5  # the iterative removal matters here
    assert mask.sum() > (z < 4).sum()
    np.testing.assert_array_equal(c.rattlers, mask)
    assert_fixed_point(c.rattlers, c.i, c.j, p.n)
    n_nr = p.n - mask.sum()
    backbone = ~(mask[i] | mask[j])
    assert c.z_mean == pytest.approx(2.0 * backbone.sum() / n_nr, rel=1e-15)


@pytest.mark.parametrize("pot", ["harmonic", "hertzian"])
def test_contact_arrays(pot):
    rng = np.random.default_rng(4)
    p = forcehet.random_packing(150, 0.7, seed=4, radii=rng.uniform(0.4, 0.6, 150))
    c = forcehet.contacts(p, forcehet.Model(pot, k=1.5))
    i, j, h, d = numpy_contacts(p)
    assert c.size == i.size > 0
    order_core = np.lexsort((np.maximum(c.i, c.j), np.minimum(c.i, c.j)))
    order_ref = np.lexsort((j, i))
    sign = np.where(c.i < c.j, 1.0, -1.0)[order_core]
    np.testing.assert_allclose(c.overlap[order_core], h[order_ref], rtol=1e-12)
    expect_f = 2 * 1.5 * h if pot == "harmonic" else 2.5 * 1.5 * h**1.5
    np.testing.assert_allclose(c.force[order_core], expect_f[order_ref], rtol=1e-12)
    np.testing.assert_allclose(c.branch[order_core] * sign[:, None], d[order_ref], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(c.normal, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(c.branch, c.normal * c.distance[:, None], atol=1e-14)
    np.testing.assert_allclose(c.contact_distance - c.distance, c.overlap, atol=1e-15)
    np.testing.assert_allclose(c.contact_distance, p.radii[c.i] + p.radii[c.j], rtol=1e-15)
    # The contacts' forces give back the evaluator's net forces.
    fvec = c.force[:, None] * c.normal
    f = np.zeros((p.n, 3))
    np.add.at(f, c.j, fvec)
    np.add.at(f, c.i, -fvec)
    np.testing.assert_allclose(f, forcehet.forces(p, forcehet.Model(pot, k=1.5)), atol=1e-12)


def test_self_image_contact_counts_twice():
    """One sphere of diameter 1 in a box of 0.9 along x touches its two x-images."""
    p = Packing(np.array([[0.3, 1.0, 1.0]]), np.array([0.5]), np.array([0.9, 3.0, 3.0]))
    c = forcehet.contacts(p)
    assert c.size == 1 and c.i[0] == 0 and c.j[0] == 0
    assert c.z[0] == 2
    np.testing.assert_allclose(c.distance, 0.9)
    assert forcehet.evaluate(p)["contacts"] == 1
    np.testing.assert_allclose(forcehet.energy(p), 0.1**2, rtol=1e-12)
