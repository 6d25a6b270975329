"""Energy, forces and stress against independent references.

- forces = -grad E by central finite differences of the core's energy;
- energy, forces and virial against an all-pairs, all-images NumPy sum written here;
- stress sigma = -(1/V) dE/d(strain) for an affine strain of box and positions: diagonal
  components through the core's energy of a stretched box, every component (off-diagonal
  too, where the box would turn triclinic) through the NumPy energy of strained branch vectors.
Both the harmonic V = k (d - r)^2 and the Hertzian V = k (d - r)^(5/2) evaluators are covered.
"""

from __future__ import annotations

import numpy as np
import pytest

import forcehet
from forcehet import Packing


def branch_vectors(x, radii, box, periodic):
    """All (pair, image) with r < d_ij: (i, j, b) with b = x_j - x_i + n L, NumPy only."""
    n = len(x)
    reach = 2.0 * radii.max()
    ii, jj = np.triu_indices(n)
    dx = x[jj] - x[ii]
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
    out_i, out_j, out_b = [], [], []
    for q in grid:
        img = base + q
        d = dx + img * box
        r2 = np.einsum("ij,ij->i", d, d)
        hit = r2 < (radii[ii] + radii[jj]) ** 2
        same = ii == jj
        hit &= ~(same & ~np.any(img != 0, axis=1))
        # A self pair through n and through -n is one interaction: keep it once (halve below).
        out_i.append(ii[hit])
        out_j.append(jj[hit])
        out_b.append(d[hit])
    i, j, b = np.concatenate(out_i), np.concatenate(out_j), np.concatenate(out_b)
    weight = np.where(i == j, 0.5, 1.0)  # each self-image pair was found twice (n and -n)
    return i, j, b, weight


def potential(name, h, k=1.0):
    """(V, F = -dV/dr) of overlap h > 0."""
    if name == "harmonic":
        return k * h**2, 2.0 * k * h
    return k * h**2.5, 2.5 * k * h**1.5


def reference(p: Packing, name="harmonic", k=1.0, strain=None):
    """Energy, forces (N, 3), virial (3, 3), contacts by NumPy; optional affine strain
    (3, 3) applied to the branch vectors (b -> (I + strain) b)."""
    x, radii, box = p.positions, p.radii, p.box
    i, j, b, w = branch_vectors(x, radii, box, p.periodic)
    if strain is not None:
        b = b @ (np.eye(3) + strain).T
    r = np.linalg.norm(b, axis=1)
    d = radii[i] + radii[j]
    keep = r < d
    i, j, b, w, r, d = i[keep], j[keep], b[keep], w[keep], r[keep], d[keep]
    v, f = potential(name, d - r, k)
    fvec = (w * f / r)[:, None] * b  # force on j
    forces = np.zeros_like(x)
    np.add.at(forces, j, fvec)
    np.add.at(forces, i, -fvec)
    virial = np.einsum("c,ca,cb->ab", w * f / r, b, b)
    return float(np.sum(w * v)), forces, virial, float(np.sum(w))


def polydisperse(n, phi, seed, box_shape=(1.0, 1.0, 1.0), periodic=(True, True, True)):
    """Random centres, radii uniform in [0.35, 0.6], box of the given aspect at phi."""
    rng = np.random.default_rng(seed)
    radii = rng.uniform(0.35, 0.6, n)
    shape = np.asarray(box_shape, float)
    vol = np.sum(4.0 / 3.0 * np.pi * radii**3) / phi
    box = shape * (vol / shape.prod()) ** (1.0 / 3.0)
    x = rng.uniform(0.0, 1.0, (n, 3)) * box
    return Packing(x, radii, box, periodic)


CASES = {
    "periodic": dict(n=40, phi=0.85, seed=1),
    "anisotropic": dict(n=30, phi=0.8, seed=2, box_shape=(4.0, 1.0, 0.6)),
    "small": dict(n=6, phi=0.9, seed=3),  # box about 1.4: shorter than twice the reach
    "tiny": dict(n=2, phi=1.2, seed=4, box_shape=(1.0, 1.3, 0.8)),  # self-image contacts
    "open_z": dict(n=30, phi=0.8, seed=5, periodic=(True, True, False)),
    "open_all": dict(n=20, phi=0.9, seed=6, periodic=(False, False, False)),
}


def case(name) -> Packing:
    return polydisperse(**CASES[name])


@pytest.mark.parametrize("pot", ["harmonic", "hertzian"])
@pytest.mark.parametrize("name", list(CASES))
def test_against_numpy_reference(name, pot):
    p = case(name)
    e, f, w, c = reference(p, pot, k=1.7)
    got = forcehet.evaluate(p, forcehet.Model(pot, k=1.7))
    assert c > 0
    assert got["contacts"] == c
    np.testing.assert_allclose(got["energy"], e, rtol=1e-12)
    np.testing.assert_allclose(got["forces"], f, rtol=0, atol=1e-12 * np.abs(f).max())
    np.testing.assert_allclose(got["virial"], w, rtol=0, atol=1e-12 * np.abs(w).max())
    # Newton's third law: the net force vanishes.
    np.testing.assert_allclose(got["forces"].sum(0), 0.0, atol=1e-12 * np.abs(f).max() * p.n)


@pytest.mark.parametrize("pot", ["harmonic", "hertzian"])
@pytest.mark.parametrize("name", list(CASES))
def test_forces_are_minus_gradient(name, pot):
    """Central differences of the core's energy, step h = 1e-6 d0."""
    p = case(name)
    f = forcehet.forces(p, forcehet.Model(pot))
    h = 1e-6
    fd = np.zeros_like(f)
    x = p.positions.copy()
    for a in range(p.n):
        for c in range(3):
            xp, xm = x.copy(), x.copy()
            xp[a, c] += h
            xm[a, c] -= h
            fd[a, c] = -(
                forcehet.energy(p.with_positions(xp), forcehet.Model(pot))
                - forcehet.energy(p.with_positions(xm), forcehet.Model(pot))
            ) / (2 * h)
    scale = np.abs(f).max()
    assert scale > 1e-3
    np.testing.assert_allclose(f, fd, rtol=0, atol=1e-6 * scale)


def strained(p: Packing, axis: int, eps: float) -> Packing:
    """Affine stretch of box and positions along one axis."""
    s = np.ones(3)
    s[axis] += eps
    return Packing(p.positions * s, p.radii, p.box * s, p.periodic)


@pytest.mark.parametrize("pot", ["harmonic", "hertzian"])
@pytest.mark.parametrize("name", ["periodic", "anisotropic", "small", "tiny"])
def test_stress_is_strain_derivative(name, pot):
    p = case(name)
    sigma = forcehet.stress(p, forcehet.Model(pot))
    vol = p.volume
    h = 1e-6
    # Diagonal: the core's own energy of stretched boxes.
    for a in range(3):
        model = forcehet.Model(pot)
        de = forcehet.energy(strained(p, a, h), model) - forcehet.energy(strained(p, a, -h), model)
        np.testing.assert_allclose(
            sigma[a, a], -de / (2 * h) / vol, rtol=1e-6, atol=1e-9 * np.abs(sigma).max()
        )
    # All nine components: NumPy energy of strained branch vectors (a sheared box).
    for a in range(3):
        for b in range(3):
            eps = np.zeros((3, 3))
            eps[a, b] = h
            de = reference(p, pot, strain=eps)[0] - reference(p, pot, strain=-eps)[0]
            np.testing.assert_allclose(
                sigma[a, b], -de / (2 * h) / vol, rtol=1e-6, atol=1e-8 * np.abs(sigma).max()
            )
    assert np.abs(sigma - np.diag(np.diag(sigma))).max() > 1e-4 * np.abs(sigma).max()
    np.testing.assert_allclose(
        forcehet.pressure(p, forcehet.Model(pot)), np.trace(sigma) / 3, rtol=1e-14
    )


def test_pressure_of_uniform_compression():
    """p = -dE/dV under isotropic compression of box and positions."""
    p = case("periodic")
    h = 1e-6
    up = Packing(p.positions * (1 + h), p.radii, p.box * (1 + h))
    dn = Packing(p.positions * (1 - h), p.radii, p.box * (1 - h))
    dv = up.volume - dn.volume
    np.testing.assert_allclose(
        forcehet.pressure(p), -(forcehet.energy(up) - forcehet.energy(dn)) / dv, rtol=1e-6
    )


def test_two_spheres_by_hand():
    """Two spheres with overlap 0.1 across a periodic face: V = k h^2, F = 2 k h."""
    # Directly 2.2 apart; through the image at x - 3 = -0.75 only 0.8 (contact at 0.9).
    p = Packing(
        np.array([[0.05, 1.0, 1.0], [2.25, 1.0, 1.0]]),
        np.array([0.45, 0.45]),
        np.array([3.0, 2.0, 2.0]),
    )
    ev = forcehet.evaluate(p, forcehet.Model(k=2.0))
    assert ev["contacts"] == 1
    np.testing.assert_allclose(ev["energy"], 2.0 * 0.1**2, rtol=1e-12)
    # Particle 1 sits at -0.75 + 3: its image is to the left of particle 0, so 0 is pushed +x.
    np.testing.assert_allclose(ev["forces"][0], [2 * 2.0 * 0.1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(ev["forces"][1], [-2 * 2.0 * 0.1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(ev["virial"][0, 0], 0.4 * 0.8, rtol=1e-12)
    ev_h = forcehet.evaluate(p, forcehet.Model("hertzian", k=2.0))
    np.testing.assert_allclose(ev_h["energy"], 2.0 * 0.1**2.5, rtol=1e-12)
    np.testing.assert_allclose(ev_h["forces"][0, 0], 2.5 * 2.0 * 0.1**1.5, rtol=1e-12)
