"""Inputs that the fuzz tests' thorough profile (HYPOTHESIS_PROFILE=thorough) found to crash,
overflow, return a silently wrong result or raise an error naming no parameter; each test
but the last failed on the code of commit 992cf20 (checked by running this file against it)
and passes now. The last checks the bounded blocks of the collinear count, which replaced a
table that a packing with vast contact numbers could not hold, against a brute-force count.
"""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet import analysis


def _crystal_with_a_doubled_centre() -> fh.Packing:
    p = fh.fcc(2)
    x = p.positions.copy()
    x[5] = x[3]
    return fh.Packing(x, p.radii, p.box, p.periodic)


def test_contacts_of_coincident_centres_are_refused_not_dropped():
    # used to leave the pair (an overlap of a whole diameter) out of the network: z = 11
    with pytest.raises(ValueError, match="positions"):
        fh.contacts(_crystal_with_a_doubled_centre())


def test_a_hessian_without_contacts_names_the_positions():
    # the message named no parameter ("the packing has no contacts")
    with pytest.raises(ValueError, match="positions"):
        fh.hessian(fh.fcc(2, phi=0.5))
    lone_pair = fh.Packing(np.array([[0.0, 0, 0], [0.5, 0, 0]]), np.ones(2), 1.0, False)
    with pytest.raises(ValueError, match=r"positions.*remove_rattlers"):
        fh.hessian(lone_pair)


def test_peak_fit_of_forces_beyond_the_model_range_is_refused():
    # used to overflow in the sums of squares (a RuntimeWarning, then inf and NaN)
    with pytest.raises(ValueError, match="f must be in"):
        analysis.gaussian_peak_fit(np.array([1.0, 2e154, 2e154]))


def test_power_law_through_one_abscissa_is_refused_naming_x():
    # used to raise numpy's LinAlgError ("Singular matrix")
    with pytest.raises(ValueError, match="x: a power law needs"):
        analysis.power_law_free_fit(np.ones(5), np.arange(1.0, 6.0))


def test_fcc_of_an_unrepresentable_diameter_names_the_diameter():
    # the message named the radii or the box, which the caller never gave
    for d in (1e308, 2e-308):
        with pytest.raises(ValueError, match="diameter"):
            fh.fcc(1, phi=0.1, diameter=d)


def test_random_packing_in_a_vast_box_keeps_its_centres():
    # phi = 1e-125 makes a box of 1e41 diameters: the ordering grid's cell count overflowed
    # an int64 (a RuntimeWarning, then centres renumbered by garbage keys)
    p = fh.random_packing(3, 1e-125, seed=0)
    q = fh.random_packing(3, 1e-125, seed=0, order="drawn")
    assert np.isfinite(p.positions).all()
    np.testing.assert_array_equal(np.sort(p.positions, axis=0), np.sort(q.positions, axis=0))


def test_with_phi_out_of_reach_names_phi():
    with pytest.raises(ValueError, match="phi"):
        fh.fcc(1).with_phi(1e-240)


def test_windows_and_grids_that_are_not_pairs_are_named():
    # None and a scalar used to raise "object of type ... has no len()"
    with pytest.raises(ValueError, match="window"):
        fh.sediment((2, 2, 3), window=None, max_steps=10)
    with pytest.raises(ValueError, match="grid"):
        analysis.stress_map(fh.fcc(2), grid=None)
    with pytest.raises(ValueError, match="window"):
        analysis.gaussian_peak_fit(np.linspace(0.5, 1.5, 50), window=3.0)


def test_stress_map_reference_needs_a_compressed_crystal():
    # phi > 1 used to raise "phi must be in (0.0, 1.0)" for a phi the caller never gave
    one = fh.Packing(np.zeros((1, 3)), np.ones(1), 1.0, False)
    with pytest.raises(ValueError, match="packings"):
        analysis.stress_map(one)


@pytest.mark.parametrize("budget", [7, 200, 2**22])
def test_collinear_pairs_in_bounded_blocks_match_a_brute_force_count(monkeypatch, budget):
    # The collinear pairs are counted in blocks of at most BOND_PAIRS_BUDGET cosines, so that
    # memory stays bounded whatever the contact numbers; small budgets split every particle's
    # (k, k) cosines into row blocks. Reference: every pair of bonds, one by one.
    from forcehet.analysis import order

    monkeypatch.setattr(order, "BOND_PAIRS_BUDGET", budget)
    p = fh.bidisperse(2, 0.3, seed=3).packing
    c = fh.contacts(p)
    b = c.backbone
    bonds = [[] for _ in range(p.n)]
    for i, j, n in zip(c.i[b], c.j[b], c.normal[b]):
        bonds[i].append(n)
        bonds[j].append(-n)
    cos_t = np.cos(np.radians(170.0)) + 1e-12
    expected = sum(
        float(np.dot(v[a], v[q])) <= cos_t
        for v in bonds
        for a in range(len(v))
        for q in range(a + 1, len(v))
    )
    out = analysis.collinear_fraction(p, c, threshold_degrees=170.0)
    assert out["n_collinear"] == expected > 0
