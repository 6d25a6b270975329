"""Fig. 8 states: the glass (liquid quenched fast) and the partially melted crystal."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet.protocols.heat_quench import fcc_order, glass, melted_crystal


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


def test_crystal_below_melting_stays_fcc():
    r = melted_crystal(3, temperature=1e-3, time=20.0, seed=1, target_order=None)
    assert r.heating_time == pytest.approx(20.0)
    assert r.order_hot > 0.9 and r.order_final > 0.999
    assert r.jammed and fh.contacts(r.packing).z_mean == pytest.approx(12.0)


def test_melting_stops_at_target_order():
    r = melted_crystal(4, temperature=0.02, time=200.0, seed=2, target_order=0.2, check_every=1.0)
    assert r.order_hot <= 0.2 and r.heating_time < 200.0
    assert r.jammed and r.params["target_order"] == 0.2


def test_bad_input():
    with pytest.raises(ValueError, match="temperature"):
        glass(10, temperature=-1.0)
    with pytest.raises(ValueError, match="temperature"):
        melted_crystal(2, temperature=0.0)
    with pytest.raises(ValueError, match="target_order"):
        melted_crystal(2, target_order=1.5)
    with pytest.raises(ValueError, match="time"):
        melted_crystal(2, time=-1.0)
