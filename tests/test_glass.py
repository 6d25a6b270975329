"""Fig. 8 states: the glass (liquid quenched fast) and the partially melted crystal."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import ks_2samp

import forcehet as fh
from forcehet.analysis.observe import observe
from forcehet.analysis.order import bond_order

#: Fig. 8's claim, as tested: the two P(f) of f = F / <F> (backbone contacts) lie within this
#: Kolmogorov-Smirnov distance, and their standard deviations within 10%.
from forcehet.figures.dynamics import SAME_PF_KS as KS_MAX
from forcehet.protocols.heat_quench import ORDER_BAND, fcc_order, glass, melted_crystal


def _f(packing):
    c = fh.contacts(packing)
    force = np.asarray(c.force)[np.asarray(c.backbone, dtype=bool)]
    return force / force.mean()


def test_fcc_order_of_crystal_and_random():
    assert fcc_order(fh.fcc(3), 3) == pytest.approx(1.0, abs=1e-12)
    shifted = fh.fcc(3).with_positions(fh.fcc(3).positions + np.array([0.3, -0.2, 0.1]))
    assert fcc_order(shifted, 3) == pytest.approx(1.0, abs=1e-12)  # amplitudes, not phases
    rnd = fh.random_packing(4000, 0.742, seed=0)
    # for N random positions |rho_G| ~ sqrt(pi / (4 N)) ~ 0.014
    assert fcc_order(rnd, 10) < 0.05


def test_glass_is_jammed_amorphous_and_seeded():
    r = glass(256, seed=3, time=30.0)
    assert r.protocol == "glass" and r.jammed
    m = r.minimization
    assert m.method == "md" and m.converged and m.pressure > 0
    assert r.packing.phi == pytest.approx(0.742, rel=1e-12)
    assert r.hot_temperature == pytest.approx(0.05, rel=0.3)  # instantaneous, N = 256
    c = fh.contacts(r.packing)
    # amorphous at phi = 0.742: well below z = 12 of fcc, above isostatic 6
    assert 6.0 < c.z_mean < 11.0
    assert r.params["seed"] == 3 and r.params["temperature"] == 0.05
    again = glass(256, seed=3, time=30.0)
    assert np.array_equal(again.packing.positions, r.packing.positions)


@pytest.fixture(scope="module")
def fig8_pair():
    """The quick scale's pair, N = 2,048 each (a few seconds each)."""
    return glass(2048, seed=0), melted_crystal(8, seed=0)


def test_melted_crystal_stays_partly_ordered(fig8_pair):
    g, m = fig8_pair
    assert m.protocol == "melted_crystal" and m.jammed and m.minimization.converged
    assert m.packing.phi == pytest.approx(0.742, rel=1e-12)
    low, high = ORDER_BAND
    # the crystal-like fraction of the result lies in the band and is said to
    assert low <= m.order_final <= high
    assert m.order_in_band == 1 and m.order_note == ""
    assert m.order_final == pytest.approx(bond_order(m.packing)["crystalline_fraction"])
    # a recrystallised box would be ~1 here; the glass is amorphous
    assert bond_order(g.packing)["crystalline_fraction"] < 0.1
    assert m.kept_fraction == pytest.approx(0.2, abs=0.02)


def test_melted_crystal_has_the_glass_force_distribution(fig8_pair):
    g, m = fig8_pair
    fg, fm = _f(g.packing), _f(m.packing)
    assert ks_2samp(fg, fm).statistic < KS_MAX
    assert fm.std() == pytest.approx(fg.std(), rel=0.1)


def test_melted_crystal_structure_differs_from_the_glass(fig8_pair):
    g, m = fig8_pair
    obs = {k: observe(r.packing) for k, r in (("glass", g), ("melted", m))}
    far = {}
    for k, o in obs.items():
        r = o["r_centres"]
        far[k] = np.sqrt(np.mean((o["g_r"][r > 3.0] - 1.0) ** 2))
    # long-range oscillations of g(r) and the crystal's angles in P(theta)
    assert far["melted"] > 1.5 * far["glass"]
    assert obs["melted"]["collinear_fraction"] > 1.5 * obs["glass"]["collinear_fraction"]


def test_melted_crystal_says_when_it_leaves_the_band():
    # a seed too large for its box takes the whole box while the packing relaxes
    big = melted_crystal(6, seed=0, crystal_fraction=0.45, time=30.0)
    assert big.order_final > ORDER_BAND[1]
    assert big.order_in_band == 0 and "above" in big.order_note
    # below melting the "melt" stays crystal too: flagged, not passed off as partly melted
    cold = melted_crystal(4, seed=1, temperature=1e-3, time=10.0)
    assert cold.order_final > 0.99 and cold.order_in_band == 0
    assert cold.heating_time == pytest.approx(10.0)
    assert cold.jammed and fh.contacts(cold.packing).z_mean == pytest.approx(12.0)


def test_melted_crystal_is_seeded():
    a = melted_crystal(4, seed=2, time=20.0, crystal_fraction=0.3)
    b = melted_crystal(4, seed=2, time=20.0, crystal_fraction=0.3)
    assert np.array_equal(a.packing.positions, b.packing.positions)
    assert a.params["seed"] == 2 and a.params["order_band"] == ORDER_BAND
    remade = fh.protocols.remake(a.params)
    assert np.array_equal(remade.packing.positions, a.packing.positions)


def test_bad_input():
    with pytest.raises(ValueError, match="temperature"):
        glass(10, temperature=-1.0)
    with pytest.raises(ValueError, match="temperature"):
        melted_crystal(2, temperature=0.0)
    with pytest.raises(ValueError, match="time"):
        melted_crystal(2, time=-1.0)
    with pytest.raises(ValueError, match="crystal_fraction"):
        melted_crystal(3, crystal_fraction=1.5)
    with pytest.raises(ValueError, match="crystal_fraction"):
        melted_crystal(3, crystal_fraction=0.6)  # the sphere would not fit the box
    with pytest.raises(ValueError, match="crystal_fraction"):
        melted_crystal(1, crystal_fraction=0.01)  # keeps no lattice site
    with pytest.raises(ValueError, match="order_band"):
        melted_crystal(3, order_band=(0.7, 0.3))
    with pytest.raises(ValueError, match="order_band"):
        melted_crystal(3, order_band=0.5)
    with pytest.raises(ValueError, match="method"):
        melted_crystal(3, method="md")


def test_fig8_ks_distance_is_scipys():
    from forcehet.figures.dynamics import ks_distance

    rng = np.random.default_rng(4)
    a, b = rng.exponential(size=3000), rng.gamma(2.0, 0.5, size=2000)
    assert ks_distance(a, b) == pytest.approx(ks_2samp(a, b).statistic, abs=1e-12)
    assert ks_distance(a, a) == 0.0
