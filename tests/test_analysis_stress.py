"""Per-particle stress against the global virial and a NumPy reference; the stress map."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet import analysis

P_FCC = 3.8694006206e-3


def test_fcc_pressure_reference():
    assert analysis.fcc_pressure(0.742) == pytest.approx(P_FCC, rel=1e-9)
    pp = analysis.particle_pressure(fh.fcc(3))
    np.testing.assert_allclose(pp, P_FCC, rtol=1e-9)


def test_particle_stress_sums_to_the_virial():
    p = fh.minimize(fh.random_packing(300, 0.742, seed=4), method="cg").packing
    c = fh.contacts(p)
    s = analysis.particle_stress(p, c)
    v = p.volume / p.n
    backbone = np.einsum(
        "c,ca,cb->ab", c.force[c.backbone], c.normal[c.backbone], c.branch[c.backbone]
    )
    np.testing.assert_allclose(v * s.sum(axis=0), backbone, rtol=1e-12, atol=1e-16)
    if c.n_rattlers == 0:
        np.testing.assert_allclose(s.sum(axis=0) * v, fh.evaluate(p)["virial"], rtol=1e-10)
    np.testing.assert_array_equal(s[c.rattlers], 0.0)


def test_particle_stress_against_numpy():
    p = fh.random_packing(200, 0.65, seed=9)
    c = fh.contacts(p)
    vol = np.random.default_rng(0).uniform(0.5, 1.5, p.n)
    ref = np.zeros((p.n, 3, 3))
    t = 0.5 * c.force[:, None, None] * c.normal[:, :, None] * c.branch[:, None, :]
    t[~c.backbone] = 0.0
    np.add.at(ref, c.i, t)
    np.add.at(ref, c.j, t)
    ref /= vol[:, None, None]
    np.testing.assert_allclose(analysis.particle_stress(p, c, vol), ref, rtol=1e-12, atol=1e-18)


def test_stress_map_of_fcc_is_zero_and_its_mean_is_the_pressure_change():
    crystal = fh.fcc(4)
    out = analysis.stress_map(crystal, grid=(4, 4))
    np.testing.assert_allclose(out["map"], 0.0, atol=1e-10)
    # One vacancy, same box: the column holding it loses stress, the map averages to
    # (p_backbone - p_ref) / p_ref.
    keep = np.ones(crystal.n, bool)
    keep[5] = False
    holed = crystal.subset(keep)
    maps = analysis.stress_map([holed, holed], grid=(4, 4), p_reference=P_FCC)
    # sum over columns of v p_i / V_col, averaged over the columns, is sum_i v p_i / V,
    # the mean particle pressure (v = V / N).
    mean_expected = (analysis.particle_pressure(holed).mean() - P_FCC) / P_FCC
    assert maps["map"].mean() == pytest.approx(mean_expected, rel=1e-10)
    x = np.mod(crystal.positions[5, :2] / crystal.box[:2], 1.0)
    col = tuple((x * 4).astype(int))
    assert maps["map"][col] == maps["map"].min() < 0
    np.testing.assert_array_equal(maps["map_err"], 0.0)
    assert maps["n_realisations"] == 2


def test_stress_map_bad_input():
    with pytest.raises(ValueError, match="axis"):
        analysis.stress_map(fh.fcc(2), axis=3)
    with pytest.raises(ValueError, match="grid"):
        analysis.stress_map(fh.fcc(2), grid=(0, 2))
    with pytest.raises(ValueError, match="packings"):
        analysis.stress_map([])
    with pytest.raises(TypeError, match="packings"):
        analysis.stress_map([fh.fcc(2), "C2"])
    # The default reference is the fcc crystal at the first packing's phi: none exists at
    # phi >= 1 (overlapping spheres) or below the fcc's contact fraction (no contacts).
    one = fh.Packing(np.zeros((1, 3)), np.ones(1), 1.0, False)
    with pytest.raises(ValueError, match=r"packings.*p_reference"):
        analysis.stress_map(one)
    with pytest.raises(ValueError, match=r"packings.*p_reference"):
        analysis.stress_map(fh.fcc(2, phi=0.6))
    assert analysis.stress_map(one, p_reference=1.0)["map"].shape == (16, 16)


def test_stress_map_reference_follows_the_unit_of_length():
    # The same crystal with every length doubled: its pressure halves (k / d0), and so does
    # the default reference, so the relative map stays zero.
    crystal = fh.fcc(3)
    big = fh.Packing(2.0 * crystal.positions, 2.0 * crystal.radii, 2.0 * crystal.box, True)
    out = analysis.stress_map(big, grid=(3, 3))
    assert out["p_reference"] == pytest.approx(P_FCC / 2, rel=1e-9)
    np.testing.assert_allclose(out["map"], 0.0, atol=1e-10)


def test_stress_map_heterogeneity_grows_with_disorder():
    from forcehet import protocols

    spread = {}
    for label in ("C2", "C11"):
        packings = [protocols.vacancies(6, label=label, seed=q).packing for q in (0, 1)]
        maps = [analysis.stress_map(p, grid=(6, 6))["map"] for p in packings]
        both = analysis.stress_map(packings, grid=(6, 6))
        np.testing.assert_allclose(both["map"], np.mean(maps, axis=0), rtol=1e-12)
        # Compression back to phi = 0.742 raises the mean pressure above the crystal's.
        assert both["map"].mean() > 0
        spread[label] = np.mean([m.std() for m in maps])
    assert spread["C11"] > 10 * spread["C2"], spread
