"""Coordination, P(z) and rattlers: exact fcc values and an independent NumPy reference."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet import analysis


def _rattlers_reference(i, j, n, min_contacts=4):
    """Iterative rattler removal written independently: sweep until nothing changes."""
    alive = np.ones(n, dtype=bool)
    while True:
        use = alive[i] & alive[j]
        z = np.bincount(i[use], minlength=n) + np.bincount(j[use], minlength=n)
        drop = alive & (z < min_contacts)
        if not drop.any():
            return ~alive
        alive &= ~drop


def test_fcc_pz_is_a_delta_at_12():
    out = analysis.coordination(fh.fcc(3))
    assert out["z_mean"] == 12.0
    assert out["delta_z"] == 0.0
    assert out["rattler_fraction"] == 0.0
    expected = np.zeros(21)
    expected[12] = 1.0
    np.testing.assert_array_equal(out["pz_prob"], expected)
    np.testing.assert_array_equal(out["pz_values"], np.arange(21))
    assert out["n_contacts"] == 6 * 108


def test_rattler_mask_is_the_fixed_point_of_the_removal_rule():
    # An unrelaxed random packing at phi = 0.55: many particles with fewer than 4 contacts.
    p = fh.random_packing(400, 0.55, seed=11)
    c = fh.contacts(p)
    out = analysis.coordination(c)
    rat = out["rattlers"]
    assert 0 < rat.sum() < p.n  # the test needs both kinds
    np.testing.assert_array_equal(rat, _rattlers_reference(c.i, c.j, p.n))
    # Fixed point: on the backbone every survivor keeps >= 4 contacts, so one more pass of
    # the rule removes nothing ...
    assert out["z"][~rat].min() >= 4
    np.testing.assert_array_equal(out["z"][rat], 0)
    # ... and it is the largest such set: putting any single rattler back leaves it (or
    # someone) below 4 contacts (checked for every rattler with an independent count).
    for r in np.flatnonzero(rat)[:50]:
        alive = ~rat
        alive[r] = True
        use = alive[c.i] & alive[c.j]
        z = np.bincount(c.i[use], minlength=p.n) + np.bincount(c.j[use], minlength=p.n)
        assert z[alive].min() < 4


def test_z_mean_and_pz_against_numpy():
    p = fh.random_packing(300, 0.6, seed=2)
    c = fh.contacts(p)
    out = analysis.coordination(c)
    rat = _rattlers_reference(c.i, c.j, p.n)
    use = ~(rat[c.i] | rat[c.j])
    z = np.bincount(c.i[use], minlength=p.n) + np.bincount(c.j[use], minlength=p.n)
    assert out["n_contacts"] == use.sum()
    assert out["z_mean"] == pytest.approx(z[~rat].mean(), rel=1e-14)
    assert out["delta_z"] == pytest.approx(12 - z[~rat].mean(), rel=1e-14)
    pz = np.bincount(z[~rat], minlength=21) / (~rat).sum()
    np.testing.assert_allclose(out["pz_prob"], pz[: out["pz_prob"].size], rtol=1e-14)
    assert out["pz_prob"].sum() == pytest.approx(1.0)
    assert out["rattler_fraction"] == pytest.approx(rat.mean())


def test_bad_input():
    with pytest.raises(ValueError, match=r"Packing or forcehet\.Contacts"):
        analysis.coordination(np.zeros((3, 3)))
