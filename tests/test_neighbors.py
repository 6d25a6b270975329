"""The neighbour list (cell list and brute force) against an all-pairs NumPy reference.

The reference below enumerates every pair i <= j and every periodic image n (integer vector)
within reach, independently of the core: a (pair, image) is listed when
|x_j - x_i + n L| < r_i + r_j + skin. A pair of a particle with its own image is one
interaction for n and -n, so it is kept once. Lists are compared as sets of (i, j, n) in a
canonical form, so that the core may order them as it likes.
"""

from __future__ import annotations

import numpy as np
import pytest

import forcehet
from forcehet import _core


def reference_pairs(x, radii, box, periodic, skin):
    """(i, j, n) with i <= j, n integer image vectors (k, 3), as a sorted set of tuples."""
    x = np.asarray(x, float)
    box = np.asarray(box, float)
    reach = 2.0 * radii.max() + skin
    out = set()
    n = len(x)
    ii, jj = np.triu_indices(n)  # i <= j, self pairs included
    dx = x[jj] - x[ii]
    # Image ranges wide enough for any offset: the raw difference is first folded by rounding.
    base = np.zeros_like(dx)
    ranges = []
    for a in range(3):
        if periodic[a]:
            base[:, a] = -np.round(dx[:, a] / box[a])
            m = int(np.ceil(reach / box[a])) + 1
            ranges.append(np.arange(-m, m + 1))
        else:
            ranges.append(np.array([0]))
    grid = np.stack(np.meshgrid(*ranges, indexing="ij"), -1).reshape(-1, 3)
    cut = radii[ii] + radii[jj] + skin
    for q in grid:
        img = base + q  # (P, 3) integer image vectors
        d = dx + img * box
        hit = np.einsum("ij,ij->i", d, d) < cut**2
        # A particle and itself without an image shift is no pair.
        hit &= ~((ii == jj) & ~np.any(img != 0, axis=1))
        for p in np.flatnonzero(hit):
            out.add(canonical(int(ii[p]), int(jj[p]), img[p]))
    return out


def canonical(i, j, img):
    """One key per interaction: i <= j, and for i == j the lexicographically positive image."""
    img = np.asarray(np.round(img), dtype=np.int64)
    if i > j:
        i, j, img = j, i, -img
    if i == j:
        nz = img[np.flatnonzero(img)]
        if nz.size and nz[0] < 0:
            img = -img
    return (i, j, *map(int, img))


def core_pairs(x, radii, box, periodic, skin, brute_force):
    """The core's list as canonical keys; asserts no entry is listed twice."""
    i, j, shift = _core.neighbor_pairs(
        np.ascontiguousarray(x, dtype=np.float64),
        radii,
        np.asarray(box, float),
        tuple(periodic),
        skin,
        brute_force,
    )
    img = shift / np.asarray(box)
    # Shifts are exact multiples of L along periodic axes and 0 along open ones.
    assert np.allclose(img, np.round(img), atol=1e-9)
    for a in range(3):
        if not periodic[a]:
            assert np.all(shift[:, a] == 0.0)
    keys = [canonical(int(a), int(b), s) for a, b, s in zip(i, j, img)]
    assert len(set(keys)) == len(keys), "a (pair, image) appears twice"
    # Every listed pair is within its cutoff, measured with the shift the core gave.
    d = x[j] - x[i] + shift
    assert np.all(np.linalg.norm(d, axis=1) < radii[i] + radii[j] + skin)
    return set(keys)


def random_case(seed, n, box, periodic, spread=1.0, polydisperse=True):
    rng = np.random.default_rng(seed)
    box = np.asarray(box, float)
    # Positions unwrapped on purpose (up to +-spread boxes away): the list must fold them.
    x = rng.uniform(-spread, 1.0 + spread, size=(n, 3)) * box
    radii = rng.uniform(0.35, 0.6, n) if polydisperse else np.full(n, 0.5)
    return x, radii, box, tuple(periodic)


CASES = [
    # (seed, n, box, periodic)
    (1, 60, (4.0, 4.0, 4.0), (True, True, True)),
    (2, 80, (7.0, 3.1, 2.3), (True, True, True)),  # anisotropic, fewer than 3 cells on z
    (3, 12, (1.5, 1.5, 1.5), (True, True, True)),  # shorter than twice the reach
    (4, 5, (0.8, 2.0, 0.9), (True, True, True)),  # tiny: particles touch their own images
    (5, 3, (0.6, 0.6, 0.6), (True, True, True)),  # tiny, many images per pair
    (6, 50, (5.0, 4.0, 3.0), (True, True, False)),  # open z (protocol iii geometry)
    (7, 40, (3.0, 6.0, 3.0), (False, True, False)),
    (8, 30, (3.0, 3.0, 3.0), (False, False, False)),
    (9, 20, (1.2, 8.0, 1.1), (True, False, True)),  # tiny periodic axes beside an open one
]


@pytest.mark.parametrize("brute_force", [False, True], ids=["cells", "brute"])
@pytest.mark.parametrize("skin", [0.0, 0.3])
@pytest.mark.parametrize("case", CASES, ids=[str(c[0]) for c in CASES])
def test_neighbor_list_matches_all_pairs(case, skin, brute_force):
    x, radii, box, periodic = random_case(*case)
    ref = reference_pairs(x, radii, box, periodic, skin)
    got = core_pairs(x, radii, box, periodic, skin, brute_force)
    assert got == ref
    assert len(ref) > 0  # the case exercises something


def test_random_boxes_many():
    """Many random boxes (lengths 0.6 .. 6, each axis periodic or not), both list builders."""
    rng = np.random.default_rng(2024)
    for trial in range(40):
        box = rng.uniform(0.6, 6.0, 3)
        periodic = tuple(bool(b) for b in rng.integers(0, 2, 3))
        n = int(rng.integers(2, 40)) if box.prod() > 8 else int(rng.integers(2, 8))
        x, radii, box, periodic = random_case(1000 + trial, n, box, periodic, spread=2.0)
        skin = float(rng.uniform(0.0, 0.5))
        ref = reference_pairs(x, radii, box, periodic, skin)
        assert core_pairs(x, radii, box, periodic, skin, False) == ref, (trial, box, periodic)
        assert core_pairs(x, radii, box, periodic, skin, True) == ref, (trial, box, periodic)


def test_fcc_one_cell_touches_twelve_images():
    """fcc with cells = 1: N = 4, each particle touches 12 images of the other 3 (4 each)."""
    p = forcehet.fcc(1)
    i, j, shift = _core.neighbor_pairs(p.positions, p.radii, p.box, p.periodic, 0.0, False)
    assert p.n == 4 and len(i) == 24  # 4 x 12 / 2
    assert np.all(i != j)  # self images are sqrt(2) a away: no contact
    per_particle = np.bincount(i, minlength=4) + np.bincount(j, minlength=4)
    assert np.all(per_particle == 12)
    # Every unordered pair of distinct particles through exactly 4 distinct images.
    pairs, counts = np.unique(np.sort(np.stack([i, j], 1), axis=1), axis=0, return_counts=True)
    assert len(pairs) == 6 and np.all(counts == 4)
    a = (forcehet.PHI_FCC / 0.742) ** (1.0 / 3.0)
    r = np.linalg.norm(p.positions[j] - p.positions[i] + shift, axis=1)
    np.testing.assert_allclose(r, a, rtol=1e-13)


def test_verlet_list_after_skin_crossing_moves():
    """The minimiser's Verlet list (small skin, many rebuilds, unwrapped drift) gives the same
    energy, forces and contact count as a fresh evaluation of the final positions."""
    p0 = forcehet.random_packing(
        300, 0.80, seed=11, radii=np.random.default_rng(3).uniform(0.4, 0.6, 300)
    )
    for steps in (7, 60, 400):
        with pytest.warns(forcehet.ConvergenceWarning):
            res = forcehet.minimize(p0, "fire", max_steps=steps, model=forcehet.Model(skin=0.02))
        moved = np.linalg.norm(res.packing.positions - p0.positions, axis=1).max()
        assert moved > 0.01  # beyond half the skin: the list had to be rebuilt
        assert res.list_builds >= 2
        fresh = forcehet.evaluate(res.packing)
        np.testing.assert_allclose(res.energy, fresh["energy"], rtol=1e-12)
        np.testing.assert_allclose(
            res.max_force, np.linalg.norm(fresh["forces"], axis=1).max(), rtol=1e-10
        )
        assert res.contacts == fresh["contacts"]
    # A big jump (no minimisation at all): far-moved particles, then the list of a new run.
    rng = np.random.default_rng(5)
    jumped = p0.with_positions(p0.positions + rng.normal(0, 2.0, p0.positions.shape))
    with pytest.warns(forcehet.ConvergenceWarning):
        res = forcehet.minimize(jumped, "cg", max_steps=5, model=forcehet.Model(skin=0.01))
    np.testing.assert_allclose(res.energy, forcehet.energy(res.packing), rtol=1e-12)
