"""Order parameters: the collinear fraction, Steinhardt q6 / Q6, the crystal-like fraction,
the Bragg amplitude and the ordered / amorphous classifier."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet import analysis
from forcehet.analysis import order
from forcehet.protocols import amorphous
from forcehet.system.packing import Packing


@pytest.fixture(scope="module")
def a1():
    return amorphous(2000, 0.742, seed=0).packing


def test_fcc_exact_values():
    p = fh.fcc(4)
    c = fh.contacts(p)
    col = order.collinear_fraction(c)
    # of the 66 pairs of 12 contacts, 6 are at 180 degrees
    assert col["collinear_fraction"] == pytest.approx(6 / 66, abs=1e-15)
    assert col["n_angle_pairs"] == 66 * p.n
    bo = order.bond_order(p, c)
    np.testing.assert_allclose(bo["q6"], 0.5745242597, atol=1e-9)
    assert bo["q6_mean"] == pytest.approx(order.Q6_FCC, abs=1e-12)
    assert bo["q6_global"] == pytest.approx(0.5745242597, abs=1e-9)
    assert bo["crystalline_fraction"] == 1.0
    assert bo["n_neighbours_mean"] == 12.0
    assert order.fcc_order(p, 4) == pytest.approx(1.0, abs=1e-12)
    assert order.lattice_cells(p, c) == 4
    obs = order.order_parameters(p, c)
    assert obs["ordered"] == 1 and analysis.ordered(obs)


def test_collinear_fraction_counts_from_the_threshold_not_a_bin():
    # Three tiny spheres touching particle 0 only, at 0, 176 and 174 degrees from the x axis
    # in the xy plane: the pairs at particle 0 are (1, 2) at 176, (1, 3) at 174 and (2, 3) at
    # 2 degrees, so one of three is collinear; the last 1.03 degree bin of P(theta) holds none.
    ang = np.radians([0.0, 176.0, 174.0])
    x = np.zeros((4, 3))
    x[1:, 0], x[1:, 1] = 0.5 * np.cos(ang), 0.5 * np.sin(ang)
    radii = np.array([0.5, 0.005, 0.005, 0.005])
    p = Packing(x + 5.0, radii, np.full(3, 10.0), (True, True, True))
    c = fh.contacts(p, min_contacts=0)
    assert c.size == 3
    assert analysis.contact_angles(c)["theta_counts"][-1] == 0
    col = order.collinear_fraction(c)
    assert col["n_angle_pairs"] == 3 and col["n_collinear"] == 1
    assert order.collinear_fraction(c, threshold_degrees=173.0)["n_collinear"] == 2
    with pytest.raises(ValueError, match="threshold_degrees"):
        order.collinear_fraction(c, threshold_degrees=200.0)


def test_amorphous_packing_is_disordered(a1):
    obs = order.order_parameters(a1)
    assert obs["collinear_fraction"] < 0.015
    assert obs["q6_global"] < 0.1
    assert 0.35 < obs["q6_mean"] < 0.5
    assert obs["crystalline_fraction"] < 0.05
    assert obs["ordered"] == 0 and not analysis.ordered(obs)


def test_half_crystal_half_amorphous_box(a1):
    crystal = fh.fcc(8)  # 2048 particles, the same box as the amorphous packing of 2048
    glass = amorphous(crystal.n, 0.742, seed=0).packing
    np.testing.assert_allclose(glass.box, crystal.box, rtol=1e-12)
    half = crystal.box[0] / 2
    xa, xc = glass.positions % glass.box, crystal.positions % crystal.box
    x = np.concatenate([xa[xa[:, 0] < half], xc[xc[:, 0] >= half]])
    n_amorphous = int(np.count_nonzero(xa[:, 0] < half))
    p = Packing(x, np.full(len(x), 0.5), crystal.box, (True, True, True))
    bo = order.bond_order(p)
    crystal_share = 1 - n_amorphous / p.n
    assert bo["crystalline_fraction"] == pytest.approx(crystal_share, abs=0.05)
    assert bo["crystalline"][n_amorphous:].mean() > 0.95
    assert bo["crystalline"][:n_amorphous].mean() < 0.05


def test_observe_carries_the_order_parameters():
    obs = analysis.observe(fh.fcc(3))
    for key in ("collinear_fraction", "q6_mean", "q6_global", "crystalline_fraction", "ordered"):
        assert key in obs
    assert obs["fcc_bragg"] == pytest.approx(1.0, abs=1e-12)
    with pytest.raises(KeyError, match="crystalline_fraction"):
        analysis.ordered({"q6_mean": 0.5})


def test_bad_input():
    with pytest.raises(ValueError, match="packing"):
        order.fcc_order(np.zeros((3, 3)), 2)
    with pytest.raises(ValueError, match="solid_bond"):
        order.bond_order(fh.fcc(2), solid_bond=2.0)
    with pytest.raises(ValueError, match="cutoff"):
        order.neighbours(fh.fcc(2), cutoff=0.5)
