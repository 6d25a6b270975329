"""The fcc crystal at phi = 0.742 against the exact values of physics.md (1e-10 relative).

The reference values are recomputed here from their closed forms (a = (phi_fcc/phi)^(1/3),
F = 2 k (1 - a), e = 6 k (1 - a)^2, p = 2 sqrt(2) F / a^2) and the closed forms are checked
against the digits printed in physics.md, so a typo in either place is caught.
"""

from __future__ import annotations

import numpy as np
import pytest

import forcehet

PHI = 0.742
PHI_FCC = np.sqrt(2.0) * np.pi / 6.0
A = (PHI_FCC / PHI) ** (1.0 / 3.0)
FORCE = 2.0 * (1.0 - A)
ENERGY_PER_PARTICLE = 6.0 * (1.0 - A) ** 2
PRESSURE = 2.0 * np.sqrt(2.0) * FORCE / A**2

# As printed in physics.md (11 significant digits).
PRINTED = {
    "phi_fcc": 0.7404804897,
    "a": 0.9993169143,
    "overlap": 6.8308568532e-4,
    "force": 1.3661713706e-3,
    "energy": 2.7996363209e-6,
    "pressure": 3.8694006206e-3,
}


def test_closed_forms_match_physics_md():
    got = {
        "phi_fcc": PHI_FCC,
        "a": A,
        "overlap": 1 - A,
        "force": FORCE,
        "energy": ENERGY_PER_PARTICLE,
        "pressure": PRESSURE,
    }
    for key, value in PRINTED.items():
        np.testing.assert_allclose(got[key], value, rtol=2e-10, err_msg=key)
    assert forcehet.PHI_FCC == pytest.approx(PHI_FCC, rel=1e-15)


@pytest.mark.parametrize("cells", [1, 2, 5, 16])
def test_fcc_exact_values(cells):
    p = forcehet.fcc(cells, phi=PHI)
    n = 4 * cells**3
    assert p.n == n
    np.testing.assert_allclose(p.phi, PHI, rtol=1e-13)
    ev = forcehet.evaluate(p)
    np.testing.assert_allclose(ev["energy"] / n, ENERGY_PER_PARTICLE, rtol=1e-10)
    np.testing.assert_allclose(forcehet.pressure(p), PRESSURE, rtol=1e-10)
    np.testing.assert_allclose(ev["mean_contact_force"], FORCE, rtol=1e-10)
    assert ev["contacts"] == 6 * n
    # The crystal is in equilibrium by symmetry, up to the rounding of the coordinates: an
    # error of one ulp of the box length L in r gives 2 k L eps per contact.
    rounding = 2.0 * p.box.max() * np.finfo(float).eps
    assert np.abs(ev["forces"]).max() < 50 * rounding
    # Isotropic stress: p on the diagonal, nothing off it.
    sigma = forcehet.stress(p)
    np.testing.assert_allclose(np.diag(sigma), PRESSURE, rtol=1e-10)
    assert np.abs(sigma - np.diag(np.diag(sigma))).max() < 1e-10 * PRESSURE

    c = forcehet.contacts(p)
    assert c.size == 6 * n
    np.testing.assert_allclose(c.force, FORCE, rtol=1e-10)
    np.testing.assert_allclose(c.overlap, 1.0 - A, rtol=1e-10)
    np.testing.assert_allclose(c.distance, A, rtol=1e-13)
    np.testing.assert_allclose(np.linalg.norm(c.normal, axis=1), 1.0, rtol=1e-14)
    assert np.all(c.z == 12)
    assert not c.rattlers.any()
    assert c.z_mean == 12.0
    assert c.small_overlaps() == 0


def test_fcc_minimizers_stay_put():
    """A minimiser started at the crystal stops at once with the exact energy."""
    p = forcehet.fcc(2, phi=PHI)
    for method in ("fire", "cg"):
        res = forcehet.minimize(p, method)
        assert res.converged and res.steps == 0
        np.testing.assert_allclose(res.energy / p.n, ENERGY_PER_PARTICLE, rtol=1e-10)
        np.testing.assert_allclose(res.pressure, PRESSURE, rtol=1e-10)


def test_fcc_contact_angles():
    """P(theta) of physics.md: of the 66 pairs of a particle's 12 contacts, 24 at 60 deg,
    12 at 90, 24 at 120 and 6 at 180."""
    p = forcehet.fcc(2, phi=PHI)
    c = forcehet.contacts(p)
    # Unit vectors from particle 0 to its 12 neighbours, from both ends of its contacts.
    u = np.concatenate([c.normal[c.i == 0], -c.normal[c.j == 0]])
    assert len(u) == 12
    cos = np.clip((u @ u.T)[np.triu_indices(12, 1)], -1, 1)
    angles = np.round(np.degrees(np.arccos(cos))).astype(int)
    values, counts = np.unique(angles, return_counts=True)
    assert dict(zip(values.tolist(), counts.tolist())) == {60: 24, 90: 12, 120: 24, 180: 6}
